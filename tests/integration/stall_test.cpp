// A controller that stalls past the participant lease while a RESET is sent (SIGSTOP for a few
// seconds: a loaded host) still gets that RESET once it is back, and the run completes: a
// stall costs time, never the run (docs/PROTOCOL.md "The end of a run"). Before Control was
// transient-local, the orchestrator's participant dropped the stalled one after its 1 s lease,
// matched it again when it came back, and the volatile Control writer gave it nothing it had
// sent meanwhile: the RESET was never answered and the run failed after --answer-timeout.
//
// The RESET is made to fall inside the stall by an operator's pause: qpf is stopped while arm
// svd runs, `cdlab pause` holds that arm for 1.5 s, `cdlab resume` lets it end, and the RESET
// of arm qpf goes out while qpf has been stopped for longer than the lease. Domain 216.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>

#include "cdlab/dds/endpoint.hpp"
#include "run_harness.hpp"

namespace fs = std::filesystem;
using namespace cdlab::test;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

const int kDomain = CDLAB_TEST_DOMAIN;

/// Resumes a stopped process however the test ends, so no child stays stopped.
struct Continue {
  pid_t pid;
  ~Continue() {
    if (pid > 0) ::kill(pid, SIGCONT);
  }
};

TEST(Stall, AControllerStoppedAcrossItsResetAnswersItWhenBackAndTheRunCompletes) {
  const fs::path dir = fresh_dir("stall", "integration");
  const std::string partition = "stall-" + std::to_string(::getpid());
  // Two arms of 600 time units (6000 samples, a fixed clock): svd, then qpf.
  const std::string toml = table1_with(
      {.duration = 600.0,
       .settle_window = 10.0,
       .arms = "[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\nconstraint_set = \"CS-1\"\n\n"
               "[[arms]]\nname = \"qpf\"\ncontroller = \"qpf\"\nconstraint_set = \"CS-1\"\n"});
  ASSERT_FALSE(toml.empty());
  const fs::path scenario = write_file(dir / "stall.toml", toml);
  const fs::path log = dir / "cdlab.log";
  const std::vector<std::string> where{"--domain", std::to_string(kDomain), "--partition",
                                       partition};
  std::vector<std::string> args{
      "run", scenario.string(), "--out", (dir / "run").string(), "--answer-timeout", "15"};
  args.insert(args.end(), where.begin(), where.end());
  auto run = start_cdlab(args, log);
  ASSERT_TRUE(wait_for_text(log, "arm svd (svd at", 60s, run.get())) << slurp(log);
  const pid_t qpf = started_pid(slurp(log), "qpf");
  ASSERT_GT(qpf, 0) << slurp(log);
  // The phase line comes before every component answered the arm's RESET: stopping qpf then
  // would hold arm svd itself (measured once in a clean-clone CI run: no sample of arm svd, the
  // pause request unanswered). Wait until arm svd's samples are in the run record.
  bool arm_running = false;
  for (const auto until = Clock::now() + 60s; !arm_running && Clock::now() < until;
       std::this_thread::sleep_for(50ms)) {
    const RunDb db(dir / "run" / "run.sqlite");
    const auto rows = db.query("SELECT count(*) FROM profile WHERE arm = 'svd'");
    arm_running = rows && !rows->empty() && !rows->front().empty() && rows->front().front() != "0";
  }
  ASSERT_TRUE(arm_running) << slurp(log);

  ASSERT_EQ(::kill(qpf, SIGSTOP), 0);
  Continue resume_qpf{qpf};
  const auto stopped = Clock::now();
  std::vector<std::string> pause{"pause"}, resume{"resume"};
  pause.insert(pause.end(), where.begin(), where.end());
  resume.insert(resume.end(), where.begin(), where.end());
  ASSERT_EQ(run_cdlab(pause, dir / "pause.log", 30), 0) << slurp(dir / "pause.log") << slurp(log);
  std::this_thread::sleep_for(1500ms);
  ASSERT_EQ(run_cdlab(resume, dir / "resume.log", 30), 0) << slurp(dir / "resume.log");
  // The RESET of arm qpf follows this line at once; qpf is still stopped.
  ASSERT_TRUE(wait_for_text(log, "arm qpf (qpf at", 60s, run.get())) << slurp(log);
  const double before_reset = std::chrono::duration<double>(Clock::now() - stopped).count();
  std::this_thread::sleep_for(500ms);
  ASSERT_EQ(::kill(qpf, SIGCONT), 0);
  resume_qpf.pid = -1;
  const double stall = std::chrono::duration<double>(Clock::now() - stopped).count();
  std::printf("qpf stopped %.2f s before the RESET of its arm, %.2f s in all\n", before_reset,
              stall);
  // Longer than the participant lease (1 s) before the RESET: the case that failed.
  EXPECT_GT(before_reset, 1.2);

  const int rc = run->wait(120s).value_or(-1);
  ASSERT_EQ(rc, 0) << slurp(log) << slurp(dir / "run" / "logs" / "qpf.log");
  EXPECT_FALSE(contains(slurp(log), "no answer to RESET")) << slurp(log);
  // The arm ran under qpf to its end: 6000 samples, every one applied from qpf.
  const auto applied = applied_rows(dir / "run" / "run.sqlite", "qpf");
  ASSERT_EQ(applied.size(), 6000u);
  for (const auto& a : applied) {
    ASSERT_EQ(a.controller, "qpf") << "sample " << a.k;
    ASSERT_EQ(a.flags & cdlab_msg_APPLIED_REJECTED, 0) << "sample " << a.k << ": " << a.reason;
  }
  EXPECT_FALSE(any_process_on_domain(kDomain));
}

}  // namespace
