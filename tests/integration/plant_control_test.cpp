// cdlab-plant's command line and supervision: malformed options and scenarios exit with code 2
// naming the problem; a malformed RESET is refused with a FAULT naming the key while the node
// stays up; standalone real time paces Ts/speed; lockstep without a live command writer holds
// (never advances) and re-publishes with repeat = true every --timeout-ms; OPEN_LOOP advances
// on the wall clock and RESUME closes the loop again; SIGTERM exits 0.

#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <limits>
#include <thread>

#include "plant_harness.hpp"

using namespace plant_test;
using cdlab::orchestrator::ChildProcess;

namespace {

// Runs cdlab-plant with `args`, returns its exit code and what it printed.
std::pair<std::optional<int>, std::string> run_plant(const std::vector<std::string>& args,
                                                     const std::string& tag) {
  const std::string log = std::filesystem::temp_directory_path() /
                          ("plant_control_" + tag + "_" + std::to_string(::getpid()) + ".log");
  std::vector<std::string> argv = {plant_exe(), "--domain", domain_arg(), "--partition",
                                   "plant-cli-" + std::to_string(::getpid())};
  argv.insert(argv.end(), args.begin(), args.end());
  std::optional<int> rc;
  {
    ChildProcess p("cdlab-plant", argv, log);
    rc = p.wait(15s);
  }
  std::string text;
  try {
    text = read_text(log);
  } catch (const std::exception&) {
  }
  std::filesystem::remove(log);
  return {rc, text};
}

std::string broken_scenario() {
  std::string text = paper_5x5_text();
  const std::string from = "n = 5\n";
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error("paper-5x5.toml has no 'n = 5' line");
  text.replace(at, from.size(), "n = -3\n");
  return text;
}

}  // namespace

TEST(PlantNode, RtPriorityRunsTheNodeUnderSchedFifo) {
  // SCHED_FIFO needs CAP_SYS_NICE (CI runs as root); without it the start is refused, which the
  // test above does not cover, so this one checks that case instead.
  const std::string log = std::filesystem::temp_directory_path() /
                          ("plant_control_rt_" + std::to_string(::getpid()) + ".log");
  ChildProcess p("cdlab-plant",
                 {plant_exe(), "--domain", domain_arg(), "--partition",
                  "plant-rt-" + std::to_string(::getpid()), "--rt-priority", "10"},
                 log);
  if (::geteuid() != 0) {
    const auto rc = p.wait(15s);
    EXPECT_EQ(rc, std::optional<int>(2));
    EXPECT_NE(read_text(log).find("--rt-priority 10"), std::string::npos) << read_text(log);
    std::filesystem::remove(log);
    return;
  }
  int policy = -1;
  for (int i = 0; i < 100 && p.running(); ++i) {
    policy = ::sched_getscheduler(p.pid());
    if (policy == SCHED_FIFO) break;
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_EQ(policy, SCHED_FIFO);
  EXPECT_TRUE(p.running()) << read_text(log);
  p.stop();
  std::filesystem::remove(log);
}

TEST(PlantNode, MalformedOptionsAndScenariosExitWithCode2NamingTheProblem) {
  {
    const auto [rc, out] = run_plant({"--speed", "0"}, "speed");
    EXPECT_EQ(rc, std::optional<int>(2));
    EXPECT_NE(out.find("--speed"), std::string::npos) << out;
  }
  {
    const auto [rc, out] = run_plant({"--rt-priority", "100"}, "rt-priority");
    EXPECT_EQ(rc, std::optional<int>(2));
    EXPECT_NE(out.find("--rt-priority"), std::string::npos) << out;
  }
  {
    const auto [rc, out] = run_plant({"--no-such-option"}, "unknown");
    EXPECT_EQ(rc, std::optional<int>(2));
    EXPECT_NE(out.find("no-such-option"), std::string::npos) << out;
  }
  {
    const std::string path = std::filesystem::temp_directory_path() /
                             ("plant_bad_" + std::to_string(::getpid()) + ".toml");
    {
      std::ofstream f(path);
      f << broken_scenario();
    }
    const auto [rc, out] = run_plant({"--scenario", path}, "scenario");
    std::filesystem::remove(path);
    EXPECT_EQ(rc, std::optional<int>(2));
    EXPECT_NE(out.find("plant.n"), std::string::npos) << out;
  }
  {
    const auto [rc, out] = run_plant({"--scenario", "paper-5x5", "--arm", "nope"}, "arm");
    EXPECT_EQ(rc, std::optional<int>(2));
    EXPECT_NE(out.find("--arm"), std::string::npos) << out;
  }
}

TEST(PlantNode, MalformedResetIsRefusedNamingTheKeyAndTheNodeStaysUp) {
  PlantHarness h;
  const auto bad = h.reset("bad", 1, {"svd", "CS-1", true, false}, broken_scenario());
  ASSERT_TRUE(bad.has_value());
  EXPECT_EQ(bad->kind, cdlab_msg_STATUS_FAULT);
  EXPECT_NE(bad->detail.find("plant.n"), std::string::npos) << bad->detail;
  // Unknown constraint set: refused, naming it.
  const auto bad_cs = h.reset("bad", 1, {"svd", "CS-9", true, false});
  ASSERT_TRUE(bad_cs.has_value());
  EXPECT_EQ(bad_cs->kind, cdlab_msg_STATUS_FAULT);
  EXPECT_NE(bad_cs->detail.find("CS-9"), std::string::npos) << bad_cs->detail;
  // Not even TOML: the parser's exception inside the RESET handler becomes a FAULT
  // "RESET: <reason>".
  const auto garbage = h.reset("bad", 1, {"svd", "CS-1", true, false}, "[plant\nn = = 5\n");
  ASSERT_TRUE(garbage.has_value());
  EXPECT_EQ(garbage->kind, cdlab_msg_STATUS_FAULT);
  EXPECT_EQ(garbage->detail.rfind("RESET: ", 0), 0u) << garbage->detail;
  EXPECT_EQ(garbage->state, "fault");
  // Not armed, and in no run (the refused RESETs changed nothing): START is refused.
  const auto early = h.start();
  ASSERT_TRUE(early.has_value());
  EXPECT_EQ(early->kind, cdlab_msg_STATUS_FAULT);
  EXPECT_NE(early->detail.find("RESET first"), std::string::npos) << early->detail;
  EXPECT_NE(early->detail.find("in run none"), std::string::npos) << early->detail;
  // Of its own run too (the standalone one, armed by nobody): not armed.
  const auto unarmed = h.answer(h.send(cdlab_msg_CONTROL_START, "plant", ""));
  ASSERT_TRUE(unarmed.has_value());
  EXPECT_EQ(unarmed->kind, cdlab_msg_STATUS_FAULT);
  EXPECT_NE(unarmed->detail.find("not armed"), std::string::npos) << unarmed->detail;
  // A good RESET afterwards works; the plant reports armed.
  const auto good = h.reset("good", 1, {"svd", "CS-1", true, false});
  ASSERT_TRUE(good.has_value());
  EXPECT_EQ(good->kind, cdlab_msg_STATUS_READY) << good->detail;
  EXPECT_EQ(good->state, "armed");
  const auto hb = h.wait_status(
      [](const StatusRecord& s) {
        return s.kind == cdlab_msg_STATUS_HEARTBEAT && s.state == "armed";
      },
      3s);
  EXPECT_TRUE(hb.has_value()) << "no armed heartbeat within 3 s";
  const auto bye = h.control(cdlab_msg_CONTROL_SHUTDOWN, "*");
  ASSERT_TRUE(bye.has_value());
  EXPECT_EQ(h.process().wait(10s), std::optional<int>(0));
}

TEST(PlantNode, StandaloneRealTimePacesTsOverSpeed) {
  // paper-5x5: Ts = 0.1, speed 5 -> one sample every 20 ms.
  PlantHarness h(
      {"--scenario", "paper-5x5", "--run-id", "rt", "--start", "--realtime", "--speed", "5"});
  std::optional<ProfileRecord> first;
  Clock::time_point t_first{};
  unsigned long long last_k = 0;
  Clock::time_point t_last{};
  int received = 0;
  while (received < 40) {
    const auto p = h.next_profile(5s);
    ASSERT_TRUE(p.has_value()) << "no Profile in real time after " << received;
    if (!first) {
      first = p;
      t_first = Clock::now();
    } else {
      EXPECT_EQ(p->k, last_k + 1);
    }
    last_k = p->k;
    t_last = Clock::now();
    ++received;
  }
  const double ms_per_sample = std::chrono::duration<double, std::milli>(t_last - t_first).count() /
                               static_cast<double>(last_k - first->k);
  EXPECT_GT(ms_per_sample, 14.0);
  EXPECT_LT(ms_per_sample, 30.0);

  // The latest valid command is applied whatever sample it names; a NaN one is refused and
  // the latest valid command stays.
  h.set_run_id("rt");
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(5, 0.3);
  h.command(999, u);
  std::optional<AppliedRecord> a;
  for (int i = 0; i < 200; ++i) {
    a = h.next_applied(2s);
    ASSERT_TRUE(a.has_value());
    if (a->controller_id == "tester") break;
  }
  ASSERT_EQ(a->controller_id, "tester");
  EXPECT_TRUE(bits_equal(a->u, u));
  EXPECT_EQ(a->flags, 0u);
  Eigen::VectorXd bad = u;
  bad(0) = std::numeric_limits<double>::quiet_NaN();
  h.command(1000, bad);
  const auto f =
      h.wait_status([](const StatusRecord& s) { return s.kind == cdlab_msg_STATUS_FAULT; }, 3s);
  ASSERT_TRUE(f.has_value());
  EXPECT_NE(f->detail.find("rejected command for sample 1000 from tester: not_a_number at "
                           "actuator 0; keeping the latest valid command"),
            std::string::npos)
      << f->detail;
  for (int i = 0; i < 5; ++i) {
    a = h.next_applied(2s);
    ASSERT_TRUE(a.has_value());
    EXPECT_TRUE(bits_equal(a->u, u));
    EXPECT_EQ(a->reason, "no new command: holding the last applied input");
  }
  h.process().signal(SIGTERM);
  EXPECT_EQ(h.process().wait(10s), std::optional<int>(0));
}

TEST(PlantNode, LockstepWithoutLiveCommandWriterHoldsAndRepublishes) {
  PlantHarness h({"--scenario", "paper-5x5", "--run-id", "hold", "--start", "--timeout-ms", "150"});
  h.drop_command_writer();
  const auto holding = h.wait_status(
      [](const StatusRecord& s) {
        return s.kind == cdlab_msg_STATUS_HEARTBEAT && s.state == "holding" &&
               s.detail == "no live command writer; holding the last applied input";
      },
      5s);
  ASSERT_TRUE(holding.has_value()) << "no holding Status";
  // Every Profile is sample 0: the plant never advances on its own in lockstep.
  int repeats = 0;
  const auto t0 = Clock::now();
  Clock::time_point t_first_repeat{}, t_last_repeat{};
  while (repeats < 6) {
    const auto p = h.next_profile(3s);
    ASSERT_TRUE(p.has_value());
    EXPECT_EQ(p->k, 0u);
    if (p->repeat) {
      if (repeats == 0) t_first_repeat = Clock::now();
      t_last_repeat = Clock::now();
      ++repeats;
    }
  }
  const double spacing =
      std::chrono::duration<double, std::milli>(t_last_repeat - t_first_repeat).count() / 5.0;
  EXPECT_GT(spacing, 120.0);
  EXPECT_LT(spacing, 300.0);
  EXPECT_LT(Clock::now() - t0, 5s);
  h.process().signal(SIGTERM);
  EXPECT_EQ(h.process().wait(10s), std::optional<int>(0));
}

TEST(PlantNode, OpenLoopAdvancesWithTheHeldInputSetConstraintsAndResume) {
  PlantHarness h({"--speed", "10"});  // open loop: one sample per 10 ms
  ASSERT_EQ(h.reset("ol", 5, {"svd", "CS-1", true, false})->kind, cdlab_msg_STATUS_READY);
  ASSERT_EQ(h.start()->kind, cdlab_msg_STATUS_READY);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(5, 0.5);
  for (unsigned long long k = 0; k < 5; ++k) {
    ASSERT_TRUE(h.profile(k).has_value());
    h.command(k, u);
    const auto a = h.next_applied();
    ASSERT_TRUE(a.has_value());
    EXPECT_EQ(a->flags, 0u);
  }
  ASSERT_TRUE(h.profile(5).has_value());
  const auto ol = h.control(cdlab_msg_CONTROL_OPEN_LOOP);
  ASSERT_TRUE(ol.has_value());
  ASSERT_EQ(ol->kind, cdlab_msg_STATUS_READY) << ol->detail;
  // Without any command the plant advances, holding 0.5 and saying so.
  for (unsigned long long k = 5; k < 15; ++k) {
    const auto a = h.next_applied(2s);
    ASSERT_TRUE(a.has_value()) << "open loop did not advance at " << k;
    EXPECT_EQ(a->k, k);
    EXPECT_EQ(a->flags, cdlab_msg_APPLIED_OPEN_LOOP);
    EXPECT_TRUE(bits_equal(a->u, u));
  }
  EXPECT_TRUE(h.wait_status(
                   [](const StatusRecord& s) {
                     return s.kind == cdlab_msg_STATUS_HEARTBEAT && s.state == "running";
                   },
                   3s)
                  .has_value());
  // CS-2 allows |u| <= 10: after the switch a command of 3 is applied unclipped.
  const auto sc = h.set_constraints("CS-2");
  ASSERT_TRUE(sc.has_value());
  ASSERT_EQ(sc->kind, cdlab_msg_STATUS_READY) << sc->detail;
  const auto resumed = h.control(cdlab_msg_CONTROL_RESUME);
  ASSERT_TRUE(resumed.has_value());
  ASSERT_EQ(resumed->kind, cdlab_msg_STATUS_READY) << resumed->detail;
  const unsigned long long K = resumed->k;
  ASSERT_TRUE(h.profile(K).has_value());
  const Eigen::VectorXd big = Eigen::VectorXd::Constant(5, 3.0);
  h.command(K, big);
  std::optional<AppliedRecord> a;
  do {
    a = h.next_applied(5s);
    ASSERT_TRUE(a.has_value()) << "closed loop did not resume at " << K;
  } while (a->k < K || (a->flags & cdlab_msg_APPLIED_OPEN_LOOP) != 0);
  EXPECT_EQ(a->k, K);
  EXPECT_EQ(a->flags, 0u);
  EXPECT_TRUE(bits_equal(a->u, big));
  ASSERT_TRUE(h.profile(K + 1).has_value());
  EXPECT_TRUE(h.data_faults().empty());
}
