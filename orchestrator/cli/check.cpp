// `cdlab check`: validate a scenario file and its controllers' settings, start nothing else.

#include <iostream>

#include "cdlab/config/scenario.hpp"
#include "cdlab/run/components.hpp"
#include "subcommand.hpp"
#include "timeout_option.hpp"

namespace cdlab::cli {
namespace {

class CheckCommand : public Subcommand {
 public:
  explicit CheckCommand(CLI::App& app)
      : Subcommand(app.add_subcommand(
            "check", "validate a scenario file (and its controllers' settings) and exit")) {
    app_->add_option("scenario", path_)->required();
    add_timeout(*app_, "--timeout", timeout_,
                "how long an external controller's --check-scenario may take");
  }

  int run() override {
    const auto s = config::load_scenario(path_);
    orchestrator::check_controllers(s, timeout_);
    std::cout << s.origin << ": scenario " << s.name << " is valid\n";
    return 0;
  }

 private:
  std::string path_;
  core::Timeout timeout_{30000};
};

}  // namespace

std::unique_ptr<Subcommand> add_check(CLI::App& app) { return std::make_unique<CheckCommand>(app); }

}  // namespace cdlab::cli
