// `cdlab report RUN_DIR [--out DIR]`: the run folder written again from RUN_DIR/run.sqlite
// alone, by the same write_run_folder `cdlab run` uses (docs/DESIGN.md §10.1). The record
// and logs/ are never touched.

#include <cstdio>
#include <filesystem>
#include <string>

#include "cdlab/orchestrator/report.hpp"
#include "cdlab/orchestrator/run_record_reader.hpp"

namespace cdlab::orchestrator {

int report_command(const std::string& run_dir, const std::string& out_dir) {
  namespace fs = std::filesystem;
  const std::string record = (fs::path(run_dir) / "run.sqlite").string();
  RecordedRun run;
  try {
    run = read_run_record(record);
  } catch (const RunRecordError& e) {
    std::fprintf(stderr, "cdlab report: %s\n", e.what());
    return 2;
  } catch (const config::ScenarioError& e) {
    std::fprintf(stderr, "cdlab report: %s: the recorded scenario is not valid: %s\n",
                 record.c_str(), e.what());
    return 2;
  }
  const std::string out = out_dir.empty() ? run_dir : out_dir;
  write_run_folder(out, run.scenario, run.result);
  std::printf("%s (seed %llu): summary.json, report.md and figures/ written to %s from %s\n",
              run.scenario.name.c_str(), static_cast<unsigned long long>(run.result.seed),
              out.c_str(), record.c_str());
  return 0;
}

}  // namespace cdlab::orchestrator
