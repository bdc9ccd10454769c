// `cdlab montecarlo`: N seeds of a scenario with the in-process cores (docs/STUDIES.md).

#include "cdlab/experiment/montecarlo.hpp"
#include "study.hpp"
#include "subcommand.hpp"

namespace cdlab::cli {
namespace {

class MonteCarloCommand : public Subcommand {
 public:
  explicit MonteCarloCommand(CLI::App& app)
      : Subcommand(
            app.add_subcommand("montecarlo", "N seeds of a scenario with the in-process cores")) {
    app_->add_option("scenario", scenario_, "shipped scenario name or TOML path")->required();
    add_study_options(*app_, o_, shard_, out_, quiet_,
                      "folder for montecarlo.json or the shard file (default runs/<scenario>-mc)");
  }

  int run() override {
    o_.progress = !quiet_;
    const auto s = config::load_scenario(scenario_);
    const Study study{"montecarlo", "-mc", nullptr,
                      [&] { return experiment::run_montecarlo_shard(s, o_); },
                      [&](const std::filesystem::path& dir) {
                        write_montecarlo(dir, experiment::run_montecarlo(s, o_));
                      }};
    return run_study(study, s, o_, shard_, out_);
  }

 private:
  std::string scenario_, out_, shard_;
  experiment::MonteCarloOptions o_;
  bool quiet_ = false;
};

}  // namespace

std::unique_ptr<Subcommand> add_montecarlo(CLI::App& app) {
  return std::make_unique<MonteCarloCommand>(app);
}

}  // namespace cdlab::cli
