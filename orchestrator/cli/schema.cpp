// `cdlab schema`: the JSON Schema of the scenario format (or, with --markdown, its key
// reference, docs/SCENARIO.md), printed from the key declarations and the shipped controllers'
// settings declarations: the same functions as cdlab-scenario-doc, so an editor's schema is
// always the installed cdlab's (`cdlab schema > cdlab.schema.json`).

#include <iostream>

#include "cdlab/config/scenario_reference.hpp"
#include "cdlab/controllers/builtin.hpp"
#include "subcommand.hpp"

namespace cdlab::cli {
namespace {

class SchemaCommand : public Subcommand {
 public:
  explicit SchemaCommand(CLI::App& app)
      : Subcommand(app.add_subcommand(
            "schema", "print the JSON Schema of the scenario format (for editors) and exit")) {
    app_->add_flag("--markdown", markdown_,
                   "print the scenario key reference (docs/SCENARIO.md) instead");
  }

  int run() override {
    const auto& kinds = controllers::builtin_controllers();
    if (markdown_)
      std::cout << config::scenario_reference_markdown(kinds);
    else
      std::cout << config::scenario_json_schema(kinds).dump(2) << "\n";
    std::cout.flush();
    return std::cout.good() ? 0 : 1;
  }

 private:
  bool markdown_ = false;
};

}  // namespace

std::unique_ptr<Subcommand> add_schema(CLI::App& app) {
  return std::make_unique<SchemaCommand>(app);
}

}  // namespace cdlab::cli
