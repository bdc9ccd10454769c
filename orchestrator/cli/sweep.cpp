// `cdlab sweep`: a Monte Carlo study at every value of numeric scenario settings
// (docs/STUDIES.md).

#include <optional>
#include <vector>

#include "cdlab/experiment/sweep.hpp"
#include "study.hpp"
#include "subcommand.hpp"

namespace cdlab::cli {
namespace {

class SweepCommand : public Subcommand {
 public:
  explicit SweepCommand(CLI::App& app)
      : Subcommand(app.add_subcommand(
            "sweep",
            "a Monte Carlo study at every value of numeric scenario settings (docs/STUDIES.md)")) {
    app_->add_option("scenario", scenario_, "shipped scenario name or TOML path")->required();
    app_->add_option("--set", sets_,
                     "KEY=V1,V2,...: the scenario's TOML key (controllers.qpf.alpha, "
                     "plant.noise_variance, identification.tests, constraint_sets.CS-1.u_max, "
                     "run.max_duration) and its values; several --set: every combination")
        ->required()
        ->expected(1)
        ->take_all()
        ->type_name("KEY=V1,V2,...");
    o_.runs = 20;
    add_study_options(*app_, o_, shard_, out_, quiet_,
                      "folder for sweep.json and sweep.svg, or the shard file (default "
                      "runs/<scenario>-sweep)");
  }

  int run() override {
    o_.progress = !quiet_;
    const auto s = config::load_scenario(scenario_);
    std::optional<experiment::Sweep> sweep;
    const Study study{"sweep", "-sweep",
                      [&] {
                        std::vector<experiment::SweepSetting> sets;
                        for (const auto& a : sets_) sets.push_back(experiment::parse_set(a));
                        sweep.emplace(s, std::move(sets));
                      },
                      [&] { return experiment::run_sweep_shard(*sweep, o_); },
                      [&](const std::filesystem::path& dir) {
                        write_sweep(dir, experiment::run_sweep(*sweep, o_));
                      }};
    return run_study(study, s, o_, shard_, out_);
  }

 private:
  std::string scenario_, out_, shard_;
  std::vector<std::string> sets_;
  experiment::MonteCarloOptions o_;
  bool quiet_ = false;
};

}  // namespace

std::unique_ptr<Subcommand> add_sweep(CLI::App& app) { return std::make_unique<SweepCommand>(app); }

}  // namespace cdlab::cli
