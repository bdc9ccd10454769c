// run_over_dds: the pieces of a run wired together (see dds_run.hpp for who does what).

#include "cdlab/run/dds_run.hpp"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <stdexcept>

#include "cdlab/record/run_record.hpp"
#include "phase_runner.hpp"
#include "run_loop.hpp"
#include "swap_coordinator.hpp"

namespace cdlab::orchestrator {

namespace fs = std::filesystem;

namespace {

/// Unique per run of this process: a component drops a Control whose (run_id, seq) it has seen.
std::string make_run_id(const config::Scenario& s, const RunOptions& o) {
  static std::atomic<int> runs{0};
  const int n = ++runs;
  std::string id = s.name + "-" + std::to_string(o.seed) + "-" + std::to_string(::getpid());
  if (n > 1) id += "-" + std::to_string(n);
  return id;
}

}  // namespace

experiment::ExperimentResult run_over_dds(const config::Scenario& s, const RunOptions& options) {
  options.validate();
  const dds::StopSignals interrupts;
  fs::create_directories(options.out_dir);
  const std::string run_id = make_run_id(s, options);
  RunRecord record((fs::path(options.out_dir) / "run.sqlite").string());
  record.run(run_id, s.name, options.seed, options.dds.domain, options.dds.partition, s.source);
  RunLoop loop(s, options, run_id, record);
  // Announce the run at once (Status is transient-local), so `cdlab swap` can queue a swap for
  // a later arm even before the components are up.
  loop.control().set_state("starting", "waiting for the components");
  SwapCoordinator swaps(s, loop);
  PhaseRunner phases(s, loop, swaps);

  experiment::ExperimentResult res;
  res.scenario = s.name;
  res.seed = options.seed;
  res.true_gains = config::true_gains(s);
  try {
    // Before any child joins the partition, where it would meet the other run's components.
    phases.listen();
    loop.start_children();
    phases.discover();
    phases.wait_readers();
    phases.identify(res);
    phases.collect_designs(res);
    for (std::size_t i = 0; i < s.run.arms.size(); ++i) phases.run_arm(i, res);
    phases.finish();
  } catch (const std::exception& e) {
    phases.abort(e.what());
    throw;
  }
  record.close();  // here, not in the destructor: a record that cannot be completed fails the run
  return res;
}

}  // namespace cdlab::orchestrator
