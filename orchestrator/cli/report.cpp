// `cdlab report RUN_DIR [--out DIR]`: the run folder written again from RUN_DIR/run.sqlite
// alone, by the same write_run_folder `cdlab run` uses (docs/DESIGN.md §10.1). The record
// and logs/ are never touched.

#include <cstdio>
#include <filesystem>
#include <string>

#include "cdlab/config/scenario.hpp"
#include "cdlab/record/run_record_reader.hpp"
#include "cdlab/report/run_folder.hpp"
#include "subcommand.hpp"

namespace cdlab::cli {
namespace {

class ReportCommand : public Subcommand {
 public:
  explicit ReportCommand(CLI::App& app)
      : Subcommand(app.add_subcommand(
            "report",
            "write a run folder's summary.json, report.md and figures again from its run.sqlite")) {
    app_->add_option("run_dir", run_dir_, "run folder of `cdlab run` (holds run.sqlite)")
        ->required();
    app_->add_option("--out", out_dir_, "write there instead of into RUN_DIR");
  }

  int run() override {
    namespace fs = std::filesystem;
    const std::string record = (fs::path(run_dir_) / "run.sqlite").string();
    orchestrator::RecordedRun recorded;
    try {
      recorded = orchestrator::read_run_record(record);
    } catch (const orchestrator::RunRecordError& e) {
      std::fprintf(stderr, "cdlab report: %s\n", e.what());
      return 2;
    } catch (const config::ScenarioError& e) {
      std::fprintf(stderr, "cdlab report: %s: the recorded scenario is not valid: %s\n",
                   record.c_str(), e.what());
      return 2;
    }
    const std::string out = out_dir_.empty() ? run_dir_ : out_dir_;
    orchestrator::write_run_folder(out, recorded.scenario, recorded.result);
    std::printf("%s (seed %llu): summary.json, report.md and figures/ written to %s from %s\n",
                recorded.scenario.name.c_str(),
                static_cast<unsigned long long>(recorded.result.seed), out.c_str(),
                record.c_str());
    return 0;
  }

 private:
  std::string run_dir_, out_dir_;
};

}  // namespace

std::unique_ptr<Subcommand> add_report(CLI::App& app) {
  return std::make_unique<ReportCommand>(app);
}

}  // namespace cdlab::cli
