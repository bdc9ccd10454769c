#pragma once
// One `cdlab` subcommand: made by its add_* function, which declares its options on the app
// (in the order of `cdlab --help`), and run by main() when the command line named it.

#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "cdlab/dds/cli_options.hpp"

namespace cdlab::cli {

class Subcommand {
 public:
  explicit Subcommand(CLI::App* app) : app_(app) {}
  virtual ~Subcommand() = default;
  Subcommand(const Subcommand&) = delete;
  Subcommand& operator=(const Subcommand&) = delete;

  /// Whether the command line named it.
  bool parsed() const { return app_->parsed(); }
  const std::string& name() const { return app_->get_name(); }
  /// Its DDS settings, which main() checks before anything starts; nullptr without any.
  virtual const dds::DdsOptions* participant_options() const { return nullptr; }
  /// Does the work; returns the exit status. Throws on failures (main() reports them).
  virtual int run() = 0;

 protected:
  CLI::App* app_;
};

// In the order of `cdlab --help`.
std::unique_ptr<Subcommand> add_run(CLI::App& app);
std::unique_ptr<Subcommand> add_montecarlo(CLI::App& app);
std::unique_ptr<Subcommand> add_sweep(CLI::App& app);
std::unique_ptr<Subcommand> add_merge(CLI::App& app);
std::unique_ptr<Subcommand> add_report(CLI::App& app);
std::unique_ptr<Subcommand> add_swap(CLI::App& app);
std::unique_ptr<Subcommand> add_pause(CLI::App& app);
std::unique_ptr<Subcommand> add_resume(CLI::App& app);
std::unique_ptr<Subcommand> add_status(CLI::App& app);
std::unique_ptr<Subcommand> add_dashboard(CLI::App& app);
std::unique_ptr<Subcommand> add_scenarios(CLI::App& app);
std::unique_ptr<Subcommand> add_check(CLI::App& app);
std::unique_ptr<Subcommand> add_schema(CLI::App& app);
std::unique_ptr<Subcommand> add_security(CLI::App& app);

}  // namespace cdlab::cli
