// Supervision of a run (docs/PROTOCOL.md "The end of a run", "Liveliness"): a component's
// death ends `cdlab run` with its name, quickly; attached components go idle when their
// orchestrator is killed and serve the next run; a plant whose integrator fails ends the run
// with its error; a second run on a domain and partition in use refuses to start.
//
// The times printed are measured here, on whatever load the machine has; the limits asserted
// are the (0.5 s to see a death, ~1 s to go idle) with a margin for a loaded 2-core CI
// machine.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cdlab/dds/endpoint.hpp"
#include "cdlab/dds/liveliness_watch.hpp"
#include "cdlab/process/child_process.hpp"
#include "run_harness.hpp"

namespace fs = std::filesystem;
using cdlab::orchestrator::ChildProcess;
using Clock = std::chrono::steady_clock;
using namespace cdlab::test;
using namespace std::chrono_literals;

namespace {

const int kDomain = CDLAB_TEST_DOMAIN;  // 80; the tests use 80-89

/// The limit for seeing a component's death, and the margin allowed under load.
constexpr double kDeathLimit = 0.5;
constexpr double kDeathAllowed = 1.0;
/// The "idle within ~1 s" after the orchestrator's death, with the same margin.
constexpr double kIdleAllowed = 1.5;

int count_of(const std::string& text, const std::string& part) {
  int n = 0;
  for (auto at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

/// A 5x5 scenario with the given model (no identification; `bump`: bump tests), one
/// controller instance svd and
/// one arm of `duration` time units (Ts = 0.1). A long one runs for minutes: the tests end it.
std::string scenario(const std::string& name, double duration, const std::string& plant_extra = "",
                     bool bump = false) {
  return "[scenario]\nname = \"" + name +
         "\"\n\n[plant]\nn = 5\nstructure = \"circulant\"\nparameters = [1.0, 0.9, 0.7]\n" +
         plant_extra + "tau = 1.0" +
         "\ntheta = 1.0\nsample_time = 0.1\nnoise_variance = 0.04\n\n"
         "[constraint_sets.CS-1]\nu_min = -1.0\nu_max = 1.0\nbend_limit = 2.0\n\n"
         "[disturbance]\nkind = \"periodic-ar1\"\nrho = 0.8\nsigma = 0.12\n\n" +
         (bump ? "[identification]\nmode = \"bump\"\ntests = 5\nactuators = [2]\nalpha = 1.0\n"
                 "scans_per_test = 1\nconstraint_set = \"CS-1\"\n\n"
               : "[identification]\nmode = \"given\"\nparameters = [1.0900, 0.9013, 0.6878]\n"
                 "gain_radius = [0.3920, 0.2772, 0.2772]\nconstraint_set = \"CS-1\"\n\n") +
         "[controllers.svd]\nstrength = 20\nlambda_min_factor = 1.7\n\n"
         "[run]\nduration = " +
         std::to_string(duration) +
         "\nsettle_window = 1.0\nseed = 1\n\n"
         "[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\nconstraint_set = \"CS-1\"\n";
}

/// Waits until the log of `cdlab run` says the arm svd runs (false: it ended or 60 s passed).
bool wait_for_arm(ChildProcess& run, const fs::path& log) {
  return wait_for_text(log, "arm svd", 60s, &run);
}

/// The wall time (Unix seconds) of the run record's "failed: ..." event; 0 when there is none.
double failure_time(const fs::path& db) {
  return RunDb(db).real(
      "SELECT wall_unix FROM event WHERE kind = 'phase' AND detail LIKE 'failed:%' ORDER BY "
      "wall_unix LIMIT 1");
}

/// The components of the scenarios above, started by the test for --attach runs.
std::vector<std::unique_ptr<ChildProcess>> start_components(int domain,
                                                            const std::string& partition,
                                                            const fs::path& dir) {
  const std::vector<std::pair<std::string, std::vector<std::string>>> specs = {
      {"plant", {kBin + "/cdlab-plant"}},
      {"identifier", {kBin + "/cdlab-identifier"}},
      {"svd",
       {kBin + "/cdlab-controller", "--controller", "svd", "--id", "svd", "--strength", "20"}}};
  std::vector<std::unique_ptr<ChildProcess>> nodes;
  for (auto [id, argv] : specs) {
    argv.insert(argv.end(), {"--domain", std::to_string(domain), "--partition", partition});
    nodes.push_back(std::make_unique<ChildProcess>(id, argv, (dir / (id + ".log")).string()));
  }
  return nodes;
}

/// The latest Status state word of every component on a domain and partition, as a Status
/// reader of the test sees it.
class StatusWatch {
 public:
  StatusWatch(int domain, const std::string& partition)
      : participant_(domain, partition), statuses_(participant_) {}
  void poll() {
    while (statuses_.take()) {
      const auto& st = statuses_.sample();
      if (st.component_id != nullptr && st.state != nullptr) state_[st.component_id] = st.state;
    }
  }
  std::string state(const std::string& component) const {
    const auto it = state_.find(component);
    return it == state_.end() ? std::string() : it->second;
  }
  /// Polls until `done()` or `timeout`; true when done.
  template <class F>
  bool wait(F&& done, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      poll();
      if (done()) return true;
      if (Clock::now() > deadline) return false;
      std::this_thread::sleep_for(2ms);
    }
  }

 private:
  cdlab::dds::Participant participant_;
  cdlab::dds::Subscription<cdlab_msg_Status> statuses_;
  std::map<std::string, std::string> state_;
};

struct Kill {
  std::string component;
  int domain;
};

std::string kill_name(const testing::TestParamInfo<Kill>& i) { return i.param.component; }
void PrintTo(const Kill& k, std::ostream* os) { *os << k.component << " on domain " << k.domain; }

}  // namespace

// kill -9 of a component `cdlab run` started (mid-arm): the run exits 1 naming it; the death
// is seen (the run record's "failed" event) within 0.5 s of the kill.
class KilledChild : public testing::TestWithParam<Kill> {};

TEST_P(KilledChild, EndsRunWithItsNameQuickly) {
  const Kill k = GetParam();
  const fs::path dir = fresh_dir("child-" + k.component, "supervision");
  const fs::path toml = write_file(dir / "long.toml", scenario("sup-long", 100000.0));
  const auto run = start_cdlab(
      {"run", toml.string(), "--out", (dir / "run").string(), "--domain", std::to_string(k.domain)},
      dir / "cdlab.log");
  ASSERT_TRUE(wait_for_arm(*run, dir / "cdlab.log")) << slurp(dir / "cdlab.log");
  std::this_thread::sleep_for(300ms);
  ASSERT_TRUE(run->running()) << slurp(dir / "cdlab.log");
  const pid_t pid = started_pid(slurp(dir / "cdlab.log"), k.component);
  ASSERT_GT(pid, 0) << slurp(dir / "cdlab.log");
  const double killed = unix_now();
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  const auto rc = run->wait(30s);
  const double exited = unix_now();
  ASSERT_TRUE(rc.has_value()) << "cdlab run still running 30 s after the kill";
  EXPECT_EQ(*rc, 1);
  const std::string log = slurp(dir / "cdlab.log");
  EXPECT_TRUE(contains(log, "component " + k.component + " died (exit code 137)")) << log;
  const double seen = failure_time(dir / "run" / "run.sqlite");
  ASSERT_GT(seen, 0) << "no failed event in the run record";
  std::printf(
      "[ measured ] kill -9 %s (child): seen after %.3f s, cdlab run exited after %.3f s "
      "(limit %.1f s to see it, allowed %.1f s under load)\n",
      k.component.c_str(), seen - killed, exited - killed, kDeathLimit, kDeathAllowed);
  EXPECT_LE(seen - killed, kDeathAllowed);
  std::this_thread::sleep_for(1s);
  EXPECT_FALSE(any_process_on_domain(k.domain));
  if (!testing::Test::HasFailure()) fs::remove_all(dir);  // kept for a look otherwise
}

INSTANTIATE_TEST_SUITE_P(Supervision, KilledChild,
                         testing::Values(Kill{"plant", kDomain}, Kill{"identifier", kDomain + 1},
                                         Kill{"svd", kDomain + 2}),
                         kill_name);

// kill -9 of an attached component (started by the test, not by `cdlab run`): its Status
// instance loses liveliness and the run exits 1 naming it, within 0.5 s of the kill.
class KilledAttached : public testing::TestWithParam<Kill> {};

TEST_P(KilledAttached, EndsRunWithItsNameQuickly) {
  const Kill k = GetParam();
  const fs::path dir = fresh_dir("attached-" + k.component, "supervision");
  const std::string partition = "sup-attached-" + std::to_string(::getpid());
  auto nodes = start_components(k.domain, partition, dir);
  const fs::path toml = write_file(dir / "long.toml", scenario("sup-long", 100000.0));
  const auto run = start_cdlab({"run", toml.string(), "--attach", "--out", (dir / "run").string(),
                                "--domain", std::to_string(k.domain), "--partition", partition},
                               dir / "cdlab.log");
  ASSERT_TRUE(wait_for_arm(*run, dir / "cdlab.log")) << slurp(dir / "cdlab.log");
  std::this_thread::sleep_for(300ms);
  ASSERT_TRUE(run->running()) << slurp(dir / "cdlab.log");
  ChildProcess* victim = nullptr;
  for (auto& n : nodes)
    if (n->name() == k.component) victim = n.get();
  ASSERT_NE(victim, nullptr);
  const double killed = unix_now();
  victim->signal(SIGKILL);
  const auto rc = run->wait(30s);
  const double exited = unix_now();
  ASSERT_TRUE(rc.has_value()) << "cdlab run still running 30 s after the kill";
  EXPECT_EQ(*rc, 1);
  const std::string log = slurp(dir / "cdlab.log");
  EXPECT_TRUE(contains(log, "component " + k.component + " is gone: its Status lost liveliness"))
      << log;
  const double seen = failure_time(dir / "run" / "run.sqlite");
  ASSERT_GT(seen, 0) << "no failed event in the run record";
  std::printf(
      "[ measured ] kill -9 %s (attached): seen after %.3f s, cdlab run exited after "
      "%.3f s (limit %.1f s to see it, allowed %.1f s under load)\n",
      k.component.c_str(), seen - killed, exited - killed, kDeathLimit, kDeathAllowed);
  EXPECT_LE(seen - killed, kDeathAllowed);
  // The others are still up: an attached component is not the orchestrator's to end.
  for (auto& n : nodes) {
    if (n.get() != victim) {
      EXPECT_TRUE(n->running()) << n->name();
    }
  }
  nodes.clear();
  if (!testing::Test::HasFailure()) fs::remove_all(dir);  // kept for a look otherwise
}

INSTANTIATE_TEST_SUITE_P(Supervision, KilledAttached,
                         testing::Values(Kill{"plant", kDomain + 3}, Kill{"svd", kDomain + 4}),
                         kill_name);

// A stall is not a death (docs/PROTOCOL.md "The end of a run"). An attached svd stopped with
// SIGSTOP until its Status lease has lapsed, as the test's own reader sees it, and continued at
// once regains its liveliness within the orchestrator's grace: the run goes on. Stopped until the
// run ends (far beyond lease and grace), it is gone, and the run ends naming it.
TEST(Supervision, AttachedComponentStalledPastItsLeaseIsForgivenButNotForever) {
  const int domain = kDomain + 9;
  const fs::path dir = fresh_dir("stalled", "supervision");
  const std::string partition = "sup-stalled-" + std::to_string(::getpid());
  cdlab::dds::Participant p(domain, partition);
  cdlab::dds::Topic<cdlab_msg_Status> topic(p);
  cdlab::dds::LivelinessWatch watch(p, topic);
  auto nodes = start_components(domain, partition, dir);
  ChildProcess* svd = nodes.at(2).get();
  ASSERT_EQ(svd->name(), "svd");
  const fs::path toml = write_file(dir / "long.toml", scenario("sup-long", 100000.0));
  const auto run = start_cdlab({"run", toml.string(), "--attach", "--out", (dir / "run").string(),
                                "--domain", std::to_string(domain), "--partition", partition},
                               dir / "cdlab.log");
  ASSERT_TRUE(wait_for_arm(*run, dir / "cdlab.log")) << slurp(dir / "cdlab.log");
  // The svd's Status writer, from the samples the watch's reader holds.
  dds_instance_handle_t writer = 0;
  cdlab::dds::Sample<cdlab_msg_Status> st;
  const auto found_by = Clock::now() + 10s;
  while (writer == 0 && Clock::now() < found_by) {
    dds_sample_info_t info;
    if (watch.take(st, info)) {
      if (info.valid_data && st->component_id != nullptr && std::string(st->component_id) == "svd")
        writer = info.publication_handle;
    } else {
      std::this_thread::sleep_for(5ms);
    }
  }
  ASSERT_NE(writer, 0u) << "no Status of svd seen";
  std::this_thread::sleep_for(300ms);

  // (1) stopped until the lease lapsed, then continued at once.
  const auto stopped = Clock::now();
  svd->signal(SIGSTOP);
  bool lapsed = false;
  while (!lapsed && Clock::now() - stopped < 5s) {
    lapsed = watch.lapsed_for(writer, Clock::now()).has_value();
    if (!lapsed) std::this_thread::sleep_for(1ms);
  }
  svd->signal(SIGCONT);
  const double stall = std::chrono::duration<double>(Clock::now() - stopped).count();
  ASSERT_TRUE(lapsed) << "svd's lease did not lapse within 5 s of SIGSTOP";
  std::this_thread::sleep_for(1500ms);
  std::printf("[ measured ] svd stopped for %.3f s (its %d ms lease lapsed): the run %s\n", stall,
              cdlab::dds::kStatusLeaseMs, run->running() ? "goes on" : "ended");
  ASSERT_TRUE(run->running()) << slurp(dir / "cdlab.log");
  EXPECT_FALSE(contains(slurp(dir / "cdlab.log"), "is gone")) << slurp(dir / "cdlab.log");
  EXPECT_FALSE(watch.lapsed_for(writer, Clock::now()).has_value()) << "svd did not come back";

  // (2) stopped until the run ends: gone.
  svd->signal(SIGSTOP);
  const auto rc = run->wait(5s);
  svd->signal(SIGCONT);
  ASSERT_TRUE(rc.has_value()) << "cdlab run still running 5 s into a stall of svd";
  EXPECT_EQ(*rc, 1);
  EXPECT_TRUE(contains(slurp(dir / "cdlab.log"), "component svd is gone"))
      << slurp(dir / "cdlab.log");
  nodes.clear();
  if (!testing::Test::HasFailure()) fs::remove_all(dir);  // kept for a look otherwise
}

// kill -9 of `cdlab run --attach` mid-arm: the attached components see the orchestrator's
// Status lose liveliness and stop as by STOP (plant and identifier idle, the controller
// standby: nothing owned) within ~1 s; a second `cdlab run --attach` with them succeeds.
TEST(Supervision, AttachedComponentsGoIdleWhenTheirOrchestratorIsKilled) {
  const int domain = kDomain + 5;
  const fs::path dir = fresh_dir("orphaned", "supervision");
  const std::string partition = "sup-orphaned-" + std::to_string(::getpid());
  auto nodes = start_components(domain, partition, dir);
  StatusWatch watch(domain, partition);
  const fs::path long_toml = write_file(dir / "long.toml", scenario("sup-long", 100000.0));
  const auto run =
      start_cdlab({"run", long_toml.string(), "--attach", "--out", (dir / "run1").string(),
                   "--domain", std::to_string(domain), "--partition", partition},
                  dir / "run1.log");
  ASSERT_TRUE(wait_for_arm(*run, dir / "run1.log")) << slurp(dir / "run1.log");
  // The arm runs: the plant steps (the check can fail), the controller owns the commands.
  ASSERT_TRUE(watch.wait(
      [&] {
        const std::string p = watch.state("plant");
        return (p == "running" || p == "holding") && watch.state("svd") == "active";
      },
      10s))
      << "plant " << watch.state("plant") << ", svd " << watch.state("svd");
  ::kill(run->pid(), SIGKILL);  // the orchestrator alone
  const auto killed = Clock::now();
  (void)run->wait(5s);
  std::map<std::string, double> idle_after;
  const std::map<std::string, std::set<std::string>> idle = {
      {"plant", {"idle"}}, {"identifier", {"idle"}}, {"svd", {"standby", "idle"}}};
  const bool all_idle = watch.wait(
      [&] {
        for (const auto& [name, words] : idle)
          if (idle_after.count(name) == 0 && words.count(watch.state(name)) > 0)
            idle_after[name] = std::chrono::duration<double>(Clock::now() - killed).count();
        return idle_after.size() == idle.size();
      },
      10s);
  for (const auto& [name, t] : idle_after)
    std::printf(
        "[ measured ] %s idle %.3f s after kill -9 of the orchestrator (~1 s wanted, "
        "allowed %.1f s under load)\n",
        name.c_str(), t, kIdleAllowed);
  ASSERT_TRUE(all_idle) << "plant " << watch.state("plant") << ", identifier "
                        << watch.state("identifier") << ", svd " << watch.state("svd");
  for (const auto& [name, t] : idle_after) EXPECT_LE(t, kIdleAllowed) << name;
  EXPECT_TRUE(contains(slurp(dir / "plant.log"), "the orchestrator of run"))
      << slurp(dir / "plant.log");
  // The plant stays idle: no Profile is published any more.
  std::this_thread::sleep_for(500ms);
  watch.poll();
  EXPECT_EQ(watch.state("plant"), "idle");
  // The same components serve the next run.
  const fs::path short_toml = write_file(dir / "short.toml", scenario("sup-short", 20.0));
  ASSERT_EQ(run_cdlab({"run", short_toml.string(), "--attach", "--out", (dir / "run2").string(),
                       "--domain", std::to_string(domain), "--partition", partition},
                      dir / "run2.log", 120),
            0)
      << slurp(dir / "run2.log");
  for (auto& n : nodes) EXPECT_TRUE(n->running()) << n->name() << " exited";
  nodes.clear();
  if (!testing::Test::HasFailure()) fs::remove_all(dir);  // kept for a look otherwise
}

// A plant whose integrator fails (plant.cvode_max_steps = 1: CVODE needs more internal steps
// for a sample and returns CV_TOO_MUCH_WORK; no valid tau makes it fail, `cdlab check` refuses
// those that did) reports one FAULT and stops; the run ends at once, in identification (bump
// tests), with the plant's error and exit code 1, not after --progress-timeout.
TEST(Supervision, PlantIntegratorFailureEndsRunWithItsError) {
  const int domain = kDomain + 6;
  const fs::path dir = fresh_dir("integrator", "supervision");
  const fs::path toml =
      write_file(dir / "steps.toml", scenario("sup-steps", 20.0, "cvode_max_steps = 1\n", true));
  const auto started = Clock::now();
  const int rc = run_cdlab({"run", toml.string(), "--out", (dir / "run").string(), "--domain",
                            std::to_string(domain), "--progress-timeout", "30"},
                           dir / "cdlab.log", 60);
  const double took = std::chrono::duration<double>(Clock::now() - started).count();
  const std::string log = slurp(dir / "cdlab.log");
  EXPECT_EQ(rc, 1) << log;
  EXPECT_TRUE(contains(log, "cdlab: component plant failed: integration from sample ")) << log;
  EXPECT_TRUE(contains(log, "failed: CVode: CV_")) << log;
  EXPECT_FALSE(contains(log, "progress")) << log;
  std::printf("[ measured ] the run with a failing integrator ended after %.3f s\n", took);
  EXPECT_LT(took, 15.0) << "the failure must end the run, not --progress-timeout (30 s)";
  const std::string plant = slurp(dir / "run" / "logs" / "plant.log");
  EXPECT_EQ(count_of(plant, "fault:"), 1) << plant;
  if (!testing::Test::HasFailure()) fs::remove_all(dir);  // kept for a look otherwise
}

// A second `cdlab run` on the domain and partition of a running one refuses to start, naming
// the domain, the partition and the other run's id, before it starts any component; the
// first run goes on.
TEST(Supervision, SecondRunOnTheSamePartitionRefuses) {
  const int domain = kDomain + 7;
  const fs::path dir = fresh_dir("collision", "supervision");
  const std::string partition = "sup-collision-" + std::to_string(::getpid());
  const fs::path long_toml = write_file(dir / "long.toml", scenario("sup-long", 100000.0));
  const auto first = start_cdlab({"run", long_toml.string(), "--out", (dir / "run1").string(),
                                  "--domain", std::to_string(domain), "--partition", partition},
                                 dir / "run1.log");
  ASSERT_TRUE(wait_for_arm(*first, dir / "run1.log")) << slurp(dir / "run1.log");
  const fs::path short_toml = write_file(dir / "short.toml", scenario("sup-short", 20.0));
  const int rc = run_cdlab({"run", short_toml.string(), "--out", (dir / "run2").string(),
                            "--domain", std::to_string(domain), "--partition", partition},
                           dir / "run2.log", 60);
  const std::string log = slurp(dir / "run2.log");
  EXPECT_EQ(rc, 1) << log;
  // run_over_dds names a run <scenario>-<seed>-<pid>; the first cdlab's pid is known here.
  const std::string first_id = "sup-long-1-" + std::to_string(first->pid());
  // Whichever of its Status samples comes first names it: the orchestrator's or a component's.
  EXPECT_TRUE(contains(log, "another run is on domain " + std::to_string(domain) + ", partition " +
                                partition + ": "))
      << log;
  EXPECT_TRUE(contains(log, "run " + first_id + " ")) << log;
  EXPECT_FALSE(contains(log, "cdlab: started")) << log;
  EXPECT_TRUE(first->running()) << slurp(dir / "run1.log");
  first->stop();
  if (!testing::Test::HasFailure()) fs::remove_all(dir);  // kept for a look otherwise
}

// A component busy in another run counts too, with no orchestrator in sight: a plant armed by
// hand (Control RESET from this test, run "by-hand") makes `cdlab run --attach` refuse.
TEST(Supervision, AttachedComponentInAnotherRunRefuses) {
  const int domain = kDomain + 8;
  const fs::path dir = fresh_dir("busy", "supervision");
  const std::string partition = "sup-busy-" + std::to_string(::getpid());
  auto nodes = start_components(domain, partition, dir);
  {
    cdlab::dds::Participant p(domain, partition);
    cdlab::dds::Writer<cdlab_msg_Control> control(p);
    ASSERT_TRUE(control.wait_for_readers(3, 20s));
    cdlab::dds::Sample<cdlab_msg_Control> reset;
    reset->command = cdlab_msg_CONTROL_RESET;
    reset->seq = 1;
    cdlab::dds::assign_string(reset->target, "plant");
    cdlab::dds::assign_string(reset->run_id, "by-hand");
    cdlab::dds::assign_string(reset->scenario_toml, scenario("sup-hand", 20.0));
    cdlab::dds::assign_string(reset->arm, "svd");
    cdlab::dds::assign_string(reset->constraint_set, "CS-1");
    reset->seed = 1;
    control.write(reset);
    StatusWatch watch(domain, partition);
    ASSERT_TRUE(watch.wait([&] { return watch.state("plant") == "armed"; }, 10s))
        << watch.state("plant");
  }
  const fs::path toml = write_file(dir / "short.toml", scenario("sup-short", 20.0));
  const int rc = run_cdlab({"run", toml.string(), "--attach", "--out", (dir / "run").string(),
                            "--domain", std::to_string(domain), "--partition", partition},
                           dir / "run.log", 60);
  const std::string log = slurp(dir / "run.log");
  EXPECT_EQ(rc, 1) << log;
  EXPECT_TRUE(contains(log, "another run is on domain " + std::to_string(domain) + ", partition " +
                                partition + ": component plant is in run by-hand (state armed)"))
      << log;
  nodes.clear();
  if (!testing::Test::HasFailure()) fs::remove_all(dir);  // kept for a look otherwise
}
