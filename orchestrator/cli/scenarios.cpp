// `cdlab scenarios`: the shipped scenarios' names.

#include <iostream>

#include "cdlab/config/scenario.hpp"
#include "subcommand.hpp"

namespace cdlab::cli {
namespace {

class ScenariosCommand : public Subcommand {
 public:
  explicit ScenariosCommand(CLI::App& app)
      : Subcommand(app.add_subcommand("scenarios", "list the shipped scenarios")) {}

  int run() override {
    for (const auto& n : config::shipped_scenarios()) std::cout << n << "\n";
    return 0;
  }
};

}  // namespace

std::unique_ptr<Subcommand> add_scenarios(CLI::App& app) {
  return std::make_unique<ScenariosCommand>(app);
}

}  // namespace cdlab::cli
