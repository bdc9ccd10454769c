// `cdlab security init DIR`: the DDS Security files (docs/SECURITY.md).

#include <iostream>

#include "cdlab/security/security_init.hpp"
#include "subcommand.hpp"

namespace cdlab::cli {
namespace {

class SecurityCommand : public Subcommand {
 public:
  explicit SecurityCommand(CLI::App& app)
      : Subcommand(app.add_subcommand("security", "DDS Security files (docs/SECURITY.md)")) {
    app_->require_subcommand(1);
    init_ = app_->add_subcommand(
        "init", "make a CA, one identity per role, the governance and the permissions in DIR");
    init_->add_option("dir", o_.dir, "folder for the files (must be empty)")->required();
    init_->add_flag("--force", o_.force, "replace the files of a non-empty DIR");
    init_->add_option("--days", o_.days, "validity of certificates and permissions")
        ->check(CLI::Range(1, 36500))
        ->capture_default_str();
  }

  int run() override {
    if (!init_->parsed()) return 0;  // require_subcommand(1): not reached
    orchestrator::security_init(o_);
    std::cout << "DDS Security files written to " << o_.dir << " (keep " << o_.dir
              << "/ca on this machine; docs/SECURITY.md)\n";
    return 0;
  }

 private:
  CLI::App* init_;
  orchestrator::SecurityInitOptions o_;
};

}  // namespace

std::unique_ptr<Subcommand> add_security(CLI::App& app) {
  return std::make_unique<SecurityCommand>(app);
}

}  // namespace cdlab::cli
