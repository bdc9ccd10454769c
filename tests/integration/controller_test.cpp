// cdlab-controller (--controller svd | qpf) over DDS (docs/PROTOCOL.md): designs on the
// ControllerDesign topic, faults on unusable models, the closed loop against
// experiment::run_in_process bit for bit (lockstep determinism, docs/DESIGN.md §2) with the test's
// plant and with cdlab-plant, live and scheduled swaps, STOP, duplicated Controls and
// exceptions in handlers. The test plays the orchestrator.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "cdlab/config/scenario.hpp"
#include "cdlab/experiment/in_process.hpp"
#include "cdlab/identifier/scenario_setup.hpp"
#include "cdlab/plant/scenario_setup.hpp"
#include "controller_harness.hpp"

using namespace cdlab;
using namespace cdlab::testing;
using cdlab::test::contains;

namespace {

using Swaps = std::vector<std::pair<double, std::string>>;

/// The paper-5x5-table1 scenario with swaps (time, controller instance) in the svd arm.
std::string with_swaps(std::string toml, const Swaps& swaps) {
  const std::string arm =
      "[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\nconstraint_set = \"CS-1\"\n";
  const auto pos = toml.find(arm);
  if (pos == std::string::npos) return {};
  std::string tables;
  for (const auto& [at, to] : swaps)
    tables += "[[arms.swaps]]\nat = " + std::to_string(at) + "\nto = \"" + to + "\"\n";
  toml.insert(pos + arm.size(), tables);
  return toml;
}

const core::DesignFact& fact(const core::DesignReport& r, const std::string& name) {
  static const core::DesignFact none{};
  const core::DesignFact* f = r.find(name);
  return f != nullptr ? *f : none;
}

/// The processes of one test; destroyed (terminated if still running) at the end.
struct Nodes {
  std::unique_ptr<orchestrator::ChildProcess> plant, identifier, svd, qpf;
  /// Starts identifier, svd and qpf (and cdlab-plant when `with_plant`).
  Nodes(const config::Scenario& s, bool with_plant) {
    if (with_plant) plant = start_node("cdlab-plant");
    identifier = start_node("cdlab-identifier");
    svd = start_controller(s, "svd");
    qpf = start_controller(s, "qpf");
  }
  std::vector<std::string> ids() const {
    std::vector<std::string> out{"identifier", "svd", "qpf"};
    if (plant) out.push_back("plant");
    return out;
  }
  /// SHUTDOWN "*": every node exits with code 0.
  void shutdown(Harness& h) {
    h.send(cdlab_msg_CONTROL_SHUTDOWN, "*");
    for (auto* p : {&plant, &identifier, &svd, &qpf}) {
      if (*p) {
        EXPECT_EQ((*p)->wait(5s), std::optional<int>(0)) << (*p)->name();
      }
    }
  }
};

/// Waits for the nodes, resets them for the first arm of the scenario and waits until both
/// controllers published a design for the run.
void bring_up_arm(Harness& h, const Nodes& nodes, const std::string& toml,
                  const config::Scenario& s, std::uint64_t seed) {
  ASSERT_TRUE(h.wait_up(nodes.ids(), 15s)) << "nodes did not come up\n" << h.dump_log();
  const std::size_t designs = h.design_count();
  const auto reset = h.reset(toml, seed, plant::arm_setup(s, s.run.arms.front()));
  ASSERT_TRUE(h.all_ready(nodes.ids(), reset));
  for (const char* c : {"svd", "qpf"})
    ASSERT_TRUE(h.wait_design(c, 10s, {}, designs)) << c << " published no design\n"
                                                    << h.dump_log();
}

/// The AppliedInputs 0 .. samples - 1 of the real plant: each exactly once, from the writer
/// `owner(k)`, equal to `expected` bit for bit.
void expect_applied(Harness& h, const std::vector<Eigen::VectorXd>& expected, long samples,
                    const std::function<std::string(long)>& owner) {
  ASSERT_TRUE(h.wait_applied(static_cast<unsigned long long>(samples - 1), 30s)) << h.dump_log();
  std::vector<Eigen::VectorXd> got(static_cast<std::size_t>(samples));
  std::vector<int> count(static_cast<std::size_t>(samples), 0);
  for (const auto& a : h.applied_log()) {
    ASSERT_LT(a.k, static_cast<unsigned long long>(samples)) << "AppliedInput past the arm";
    got[a.k] = a.u;
    ++count[a.k];
    EXPECT_EQ(a.controller_id, owner(static_cast<long>(a.k))) << "sample " << a.k;
    EXPECT_EQ(a.flags & cdlab_msg_APPLIED_REJECTED, 0u) << "sample " << a.k;
  }
  for (long k = 0; k < samples; ++k) {
    const auto i = static_cast<std::size_t>(k);
    ASSERT_EQ(count[i], 1) << "AppliedInput " << k;
    ASSERT_TRUE(bit_equal(got[i], expected[i])) << "sample " << k;
  }
}

/// Every ActuatorCommand the test saw for samples 0 .. samples - 1 came from `owner(k)`, and
/// each sample was answered once (plus one re-send per repeated Profile of it).
void expect_answered_once(Harness& h, long samples, const std::function<std::string(long)>& owner) {
  h.pump();
  std::vector<int> commands(static_cast<std::size_t>(samples), 0);
  std::vector<int> repeats(static_cast<std::size_t>(samples), 0);
  for (const auto& c : h.command_log()) {
    ASSERT_LT(c.k, static_cast<unsigned long long>(samples)) << "command past the arm";
    EXPECT_EQ(c.controller_id, owner(static_cast<long>(c.k))) << "sample " << c.k;
    ++commands[c.k];
  }
  for (const auto& p : h.profile_log())
    if (p.k < static_cast<unsigned long long>(samples) && p.repeat) ++repeats[p.k];
  for (long k = 0; k < samples; ++k) {
    const auto i = static_cast<std::size_t>(k);
    EXPECT_GE(commands[i], 1) << "sample " << k << " not answered";
    EXPECT_LE(commands[i], 1 + repeats[i]) << "sample " << k << " answered more than once";
  }
}

/// Sends a Control twice with the same seq; both copies get the same READY.
void send_twice(Harness& h, const std::string& who,
                const std::function<unsigned long long()>& send) {
  const auto seq = send();
  h.send_again();
  const auto a = h.answers(who, seq, 2, 5s);
  ASSERT_EQ(a.size(), 2u) << who << " seq " << seq << "\n" << h.dump_log();
  EXPECT_EQ(a[0].kind, cdlab_msg_STATUS_READY) << a[0].detail;
  EXPECT_EQ(a[1].kind, a[0].kind);
  EXPECT_EQ(a[1].detail, a[0].detail);
  EXPECT_FALSE(h.answers(who, seq, 3, 300ms).size() > 2) << "answered three times";
}

}  // namespace

// (2) Table 1 model: the SVD node's ControllerDesign has mu_total 0.5416 (paper) and 3
// controlled directions (gain 4.2682 and the pair 0.5342; the third gain's interval contains
// zero), the facts the in-process design reports bit for bit; a malformed model gives FAULT,
// the node stays up and the previous design stays.
TEST(ControllerNode, SvdTable1DesignAndMalformedModelFault) {
  const std::string toml = scenario_text("paper-5x5-table1");
  const config::Scenario s = config::parse_scenario(toml, "paper-5x5-table1");
  Harness h("ctrl-design");
  Nodes nodes(s, false);
  bring_up_arm(h, nodes, toml, s, 1);
  if (HasFatalFailure()) return;
  const core::ProcessModel given = ident::scenario_given_model(s);
  const auto in_process = experiment::design_reports(s, given);

  const auto d = h.wait_design("svd", 1s);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->kind, "svd");
  EXPECT_EQ(d->model_version, 1u);
  EXPECT_FALSE(d->unchanged);
  const double mu_total = d->report.number("mu_total", -1.0);
  EXPECT_NEAR(mu_total, 0.5416, 1e-3);
  EXPECT_NEAR(mu_total, s.paper.design.at("svd").at("mu_total"), 1e-3);
  EXPECT_EQ(d->report.number("controlled_directions", -1.0), 3.0);
  std::printf("svd design over DDS (Table 1 model): mu_total = %.6f, %g controlled directions\n",
              mu_total, d->report.number("controlled_directions"));
  // One entry per controlled direction (the pair of spatial frequency 1 twice).
  const auto& lambda = fact(d->report, "lambda").values;
  const auto& mu = fact(d->report, "mu").values;
  ASSERT_EQ(lambda.size(), 3u);
  ASSERT_EQ(mu.size(), 3u);
  EXPECT_EQ(*std::max_element(mu.begin(), mu.end()), mu_total);
  for (const double l : lambda) EXPECT_GE(l, 1.7 * s.plant.theta - 1e-12);
  ASSERT_EQ(in_process.count("svd"), 1u);
  EXPECT_TRUE(same_design(d->report, in_process.at("svd")));

  // QPF: constraint set and move filter alpha = 1 - exp(-Ts / (1.7 theta + tau)) (docs/DESIGN.md
  // §6).
  const auto q = h.wait_design("qpf", 1s);
  ASSERT_TRUE(q);
  EXPECT_EQ(q->kind, "qpf");
  EXPECT_EQ(fact(q->report, "constraint_set").text, "CS-1");
  EXPECT_NEAR(q->report.number("alpha", -1.0), 1.0 - std::exp(-0.1 / 2.7), 1e-12);
  EXPECT_TRUE(same_design(q->report, in_process.at("qpf")));

  // A model with gains of the wrong length: FAULT, the process stays up and keeps beating.
  const std::size_t designs_before = h.design_count();
  dds::Sample<cdlab_msg_ProcessModel> msg;
  dds::to_message(given, *msg);
  dds::assign_string(msg->run_id, h.run_id());
  msg->version = 50;
  msg->gains._length = 2;
  h.model_writer().write(msg);
  for (const char* c : {"svd", "qpf"}) {
    ASSERT_TRUE(h.wait_status(
        [&](const StatusRecord& x) {
          return x.component == c && x.kind == cdlab_msg_STATUS_FAULT && x.control_seq == 0;
        },
        5s))
        << c << "\n"
        << h.dump_log();
    EXPECT_TRUE(contains(h.found().detail, "gains")) << h.found().detail;
    EXPECT_TRUE(contains(h.found().detail, "previous design stays")) << h.found().detail;
  }
  const std::size_t after = h.log_size();
  int beats = 0;
  ASSERT_TRUE(h.wait_status(
      [&](const StatusRecord& x) {
        beats += x.component == "svd" && x.kind == cdlab_msg_STATUS_HEARTBEAT ? 1 : 0;
        return beats >= 2;
      },
      3s, after))
      << "heartbeats stopped after the fault";
  EXPECT_TRUE(nodes.svd->running());
  EXPECT_TRUE(nodes.qpf->running());
  EXPECT_EQ(h.design_count(), designs_before) << "a design for the unusable model";

  // The previous design is still in force: a good model of a new version is reported as
  // unchanged (same content), with the same mu.
  core::ProcessModel good = given;
  good.version = 51;
  dds::to_message(good, *msg);
  dds::assign_string(msg->run_id, h.run_id());
  h.model_writer().write(msg);
  const auto d2 = h.wait_design(
      "svd", 5s, [](const DesignRecord& x) { return x.model_version == 51; }, designs_before);
  ASSERT_TRUE(d2) << h.dump_log();
  EXPECT_TRUE(d2->unchanged);
  EXPECT_EQ(d2->report.number("mu_total"), mu_total);
  EXPECT_TRUE(same_design(d2->report, d->report));
  nodes.shutdown(h);
}

// (3) Closed loop, arm "svd" of paper-5x5-table1, plant loop in the test: the applied inputs
// of 100 samples equal experiment::run_in_process's, bit for bit; then a second arm with a
// swap svd -> qpf at sample 50 (ACTIVATE qpf / DEACTIVATE svd at 50) equals the in-process
// swap.
TEST(ControllerNode, ClosedLoopSvdArmEqualsInProcessWithTestPlant) {
  const long samples = 100;
  const std::uint64_t seed = 3;
  const std::string toml = scenario_text("paper-5x5-table1");
  const config::Scenario s = config::parse_scenario(toml, "paper-5x5-table1");
  const auto want = experiment::run_in_process(s, seed, true).records.front().inputs();
  ASSERT_GE(static_cast<long>(want.size()), samples);

  Harness h("ctrl-loop");
  Nodes nodes(s, false);
  bring_up_arm(h, nodes, toml, s, seed);
  if (HasFatalFailure()) return;
  ASSERT_TRUE(h.all_ready({"svd"}, h.activate("svd", 0)));
  const auto got = h.run_plant(s, seed, plant::arm_setup(s, s.run.arms.front()), samples);
  ASSERT_EQ(static_cast<long>(got.size()), samples) << h.dump_log();
  for (long k = 0; k < samples; ++k)
    ASSERT_TRUE(bit_equal(got[static_cast<std::size_t>(k)], want[static_cast<std::size_t>(k)]))
        << "sample " << k;
  EXPECT_GT(want[static_cast<std::size_t>(samples - 1)].norm(), 0.0);  // the loop acted
  std::printf(
      "svd arm over DDS: u_100 = [%s], |u_100| = %.6f, bit-identical for %ld samples\n",
      [&] {
        std::string t;
        for (Eigen::Index i = 0; i < got.back().size(); ++i)
          t += (i ? ", " : "") + std::to_string(got.back()(i));
        return t;
      }()
          .c_str(),
      got.back().norm(), samples);
  for (const auto& id : h.commands_from()) EXPECT_EQ(id, "svd");
  EXPECT_EQ(h.repeats(), 0);

  // Same run again with a swap to QPF at t = 5 (sample 50).
  const std::string swap_toml = with_swaps(toml, {{5.0, "qpf"}});
  ASSERT_FALSE(swap_toml.empty());
  const config::Scenario s2 = config::parse_scenario(swap_toml, "swap");
  ASSERT_EQ(s2.run.arms.front().swaps.size(), 1u);
  const auto want2 = experiment::run_in_process(s2, seed, true).records.front().inputs();
  const auto setup = plant::arm_setup(s2, s2.run.arms.front());
  ASSERT_TRUE(h.all_ready({"identifier", "svd", "qpf"}, h.reset(swap_toml, seed, setup)));
  // A late Profile of the previous arm (same run id) reaching the controllers after their
  // RESET must not be taken for a sample of this arm.
  h.publish_stale_profile(321, s2.plant.n);
  std::this_thread::sleep_for(50ms);
  ASSERT_TRUE(h.all_ready({"svd"}, h.activate("svd", 0)));
  ASSERT_TRUE(h.all_ready({"qpf"}, h.activate("qpf", 50)));
  ASSERT_TRUE(h.all_ready({"svd"}, h.deactivate("svd", 50)));
  const std::size_t before = h.commands_from().size();
  const auto got2 = h.run_plant(s2, seed, setup, samples);
  ASSERT_EQ(static_cast<long>(got2.size()), samples) << h.dump_log();
  for (long k = 0; k < samples; ++k)
    ASSERT_TRUE(bit_equal(got2[static_cast<std::size_t>(k)], want2[static_cast<std::size_t>(k)]))
        << "sample " << k;
  for (long k = 0; k < samples; ++k)
    EXPECT_EQ(h.commands_from()[before + static_cast<std::size_t>(k)], k < 50 ? "svd" : "qpf")
        << "sample " << k;
  // The swap changed the inputs (QPF moves differently from SVD).
  EXPECT_FALSE(bit_equal(got2.back(), got.back()));
  EXPECT_TRUE(h.faults().empty()) << h.dump_log();
  nodes.shutdown(h);
}

// Protocol rule 5: a repeated Profile k is answered with the same command, without a second
// step (a second step would move the SVD integrators and break the equality).
TEST(ControllerNode, RepeatedProfilesGetTheSameCommandWithoutSecondStep) {
  const long samples = 60;
  const std::uint64_t seed = 5;
  const std::string toml = scenario_text("paper-5x5-table1");
  const config::Scenario s = config::parse_scenario(toml, "paper-5x5-table1");
  const auto want = experiment::run_in_process(s, seed, true).records.front().inputs();
  Harness h("ctrl-repeat");
  Nodes nodes(s, false);
  bring_up_arm(h, nodes, toml, s, seed);
  if (HasFatalFailure()) return;
  ASSERT_TRUE(h.all_ready({"svd"}, h.activate("svd", 0)));
  const auto got = h.run_plant(s, seed, plant::arm_setup(s, s.run.arms.front()), samples, 3s, true);
  ASSERT_EQ(static_cast<long>(got.size()), samples) << h.dump_log();
  EXPECT_EQ(h.mismatched_repeats(), 0);
  for (long k = 0; k < samples; ++k)
    ASSERT_TRUE(bit_equal(got[static_cast<std::size_t>(k)], want[static_cast<std::size_t>(k)]))
        << "sample " << k;
  EXPECT_TRUE(h.faults().empty()) << h.dump_log();
  nodes.shutdown(h);
}

// (3) with the real plant process: AppliedInput of 100 samples (START until_sample 100)
// equals run_in_process; then a live swap svd -> qpf at sample 50 (PAUSE plant at 50,
// ACTIVATE qpf / DEACTIVATE svd at 50 while paused, RESUME) equals the in-process swap.
TEST(ControllerNode, ClosedLoopSvdArmEqualsInProcessWithRealPlant) {
  const long samples = 100;
  const std::uint64_t seed = 3;
  const std::string toml = scenario_text("paper-5x5-table1");
  const config::Scenario s = config::parse_scenario(toml, "paper-5x5-table1");
  const auto want = experiment::run_in_process(s, seed, true).records.front().inputs();

  Harness h("ctrl-loop-plant");
  Nodes nodes(s, true);
  bring_up_arm(h, nodes, toml, s, seed);
  if (HasFatalFailure()) return;
  ASSERT_TRUE(h.all_ready({"svd"}, h.activate("svd", 0)));
  ASSERT_TRUE(h.all_ready({"plant"}, h.start_plant(samples)));
  expect_applied(h, want, samples, [](long) { return std::string("svd"); });
  expect_answered_once(h, samples, [](long) { return std::string("svd"); });
  EXPECT_TRUE(h.wait_status(
      [](const StatusRecord& x) { return x.component == "plant" && x.state == "finished"; }, 5s));
  EXPECT_TRUE(h.faults().empty()) << h.dump_log();

  // Again with a live swap svd -> qpf at sample 50, ownership passing on the real plant.
  const std::string swap_toml = with_swaps(toml, {{5.0, "qpf"}});
  const config::Scenario s2 = config::parse_scenario(swap_toml, "swap");
  const auto want2 = experiment::run_in_process(s2, seed, true).records.front().inputs();
  const auto setup = plant::arm_setup(s2, s2.run.arms.front());
  ASSERT_TRUE(h.all_ready(nodes.ids(), h.reset(swap_toml, seed, setup)));
  h.clear_data();
  ASSERT_TRUE(h.all_ready({"svd"}, h.activate("svd", 0)));
  ASSERT_TRUE(h.all_ready({"plant"}, h.pause_plant(50)));
  const std::size_t mark = h.log_size();
  ASSERT_TRUE(h.all_ready({"plant"}, h.start_plant(samples)));
  ASSERT_TRUE(h.wait_status(
      [](const StatusRecord& x) {
        return x.component == "plant" && x.state == "paused" &&
               contains(x.detail, "before sample 50");
      },
      20s, mark))
      << h.dump_log();
  ASSERT_TRUE(h.wait_applied(49, 1s));
  // The swap, live: the controllers take it while the plant holds before sample 50.
  ASSERT_TRUE(h.all_ready({"qpf"}, h.activate("qpf", 50)));
  ASSERT_TRUE(h.all_ready({"svd"}, h.deactivate("svd", 50)));
  ASSERT_TRUE(h.all_ready({"plant"}, h.send(cdlab_msg_CONTROL_RESUME, "plant")));
  const auto owner = [](long k) { return std::string(k < 50 ? "svd" : "qpf"); };
  expect_applied(h, want2, samples, owner);
  expect_answered_once(h, samples, owner);
  EXPECT_TRUE(h.faults().empty()) << h.dump_log();
  nodes.shutdown(h);
}

// (e) A swap A -> B -> A scheduled in one arm (ACTIVATE qpf + DEACTIVATE svd at 30, ACTIVATE
// svd + DEACTIVATE qpf at 60, all before START): every sample is answered exactly once by the
// right writer and the arm equals run_in_process with swaps [{3.0, qpf}, {6.0, svd}] bit for
// bit. (c) Every Control is written twice with the same seq: each is answered twice with the
// same answer and executed once (the arm is unchanged).
TEST(ControllerNode, ScheduledSwapThereAndBackEqualsInProcess) {
  const long samples = 100;
  const std::uint64_t seed = 9;
  const std::string toml =
      with_swaps(scenario_text("paper-5x5-table1"), {{3.0, "qpf"}, {6.0, "svd"}});
  ASSERT_FALSE(toml.empty());
  const config::Scenario s = config::parse_scenario(toml, "swap-there-and-back");
  ASSERT_EQ(s.run.arms.front().swaps.size(), 2u);
  const auto want = experiment::run_in_process(s, seed, true).records.front().inputs();
  ASSERT_GE(static_cast<long>(want.size()), samples);
  // The swaps matter: without them the arm differs from sample 31 on.
  const config::Scenario plain =
      config::parse_scenario(scenario_text("paper-5x5-table1"), "paper-5x5-table1");
  const auto no_swap = experiment::run_in_process(plain, seed, true).records.front().inputs();
  EXPECT_TRUE(bit_equal(no_swap[29], want[29]));
  EXPECT_FALSE(bit_equal(no_swap[samples - 1], want[samples - 1]));

  Harness h("ctrl-there-and-back");
  Nodes nodes(s, true);
  bring_up_arm(h, nodes, toml, s, seed);
  if (HasFatalFailure()) return;
  h.clear_data();
  send_twice(h, "svd", [&] { return h.activate("svd", 0); });
  send_twice(h, "qpf", [&] { return h.activate("qpf", 30); });
  send_twice(h, "svd", [&] { return h.deactivate("svd", 30); });
  send_twice(h, "svd", [&] { return h.activate("svd", 60); });
  send_twice(h, "qpf", [&] { return h.deactivate("qpf", 60); });
  if (HasFatalFailure()) return;
  send_twice(h, "plant", [&] { return h.start_plant(samples); });
  if (HasFatalFailure()) return;
  const auto owner = [](long k) { return std::string(k >= 30 && k < 60 ? "qpf" : "svd"); };
  expect_applied(h, want, samples, owner);
  expect_answered_once(h, samples, owner);
  // The arm ends by itself after sample 99: nothing more for 1 s.
  ASSERT_TRUE(h.wait_status(
      [](const StatusRecord& x) { return x.component == "plant" && x.state == "finished"; }, 5s));
  const std::size_t applied = h.applied_log().size();
  const std::size_t commands = h.command_log().size();
  std::this_thread::sleep_for(1s);
  h.pump();
  EXPECT_EQ(h.applied_log().size(), applied);
  EXPECT_EQ(h.command_log().size(), commands);
  for (const auto& p : h.profile_log()) EXPECT_LT(p.k, static_cast<unsigned long long>(samples));
  // svd still owns the samples from 60 on, qpf none any more.
  const std::size_t mark = h.log_size();
  for (const auto& [name, word] : {std::pair{"svd", "active"}, std::pair{"qpf", "standby"}}) {
    const std::string who = name, state = word;
    EXPECT_TRUE(h.wait_status(
                    [&](const StatusRecord& x) {
                      return x.component == who && x.kind == cdlab_msg_STATUS_HEARTBEAT;
                    },
                    2s, mark) &&
                h.found().state == state)
        << who << " is " << h.found().state;
  }
  EXPECT_TRUE(h.faults().empty()) << h.dump_log();
  nodes.shutdown(h);
}

// (b) STOP of the controller: standby, its command instance unregistered (no writer left;
// the plant holds the last input and reports holding, nothing more is applied); STOP of the
// plant: idle, no more Profiles.
TEST(ControllerNode, StopLeavesNoCommandWriterAndStopsThePlant) {
  const std::string toml = scenario_text("paper-5x5-table1");
  const config::Scenario s = config::parse_scenario(toml, "paper-5x5-table1");
  Harness h("ctrl-stop");
  Nodes nodes(s, true);
  bring_up_arm(h, nodes, toml, s, 2);
  if (HasFatalFailure()) return;
  ASSERT_TRUE(h.all_ready({"svd"}, h.activate("svd", 0)));
  ASSERT_TRUE(h.all_ready({"plant"}, h.start_plant(0)));
  ASSERT_TRUE(h.wait_applied(20, 20s)) << h.dump_log();

  const auto stop = h.answer("svd", h.send(cdlab_msg_CONTROL_STOP, "svd"));
  ASSERT_TRUE(stop) << h.dump_log();
  EXPECT_EQ(stop->kind, cdlab_msg_STATUS_READY) << stop->detail;
  EXPECT_EQ(stop->state, "standby");
  EXPECT_TRUE(h.wait_no_command_writer(2s)) << "svd still registered the command instance";
  EXPECT_TRUE(h.wait_status(
      [](const StatusRecord& x) { return x.component == "plant" && x.state == "holding"; }, 3s))
      << "the plant did not report holding\n"
      << h.dump_log();
  // At most the sample in flight is applied after the STOP; then the plant only repeats the
  // Profile it waits on.
  std::this_thread::sleep_for(300ms);
  h.pump();
  const std::size_t applied = h.applied_log().size();
  const unsigned long long waiting = h.applied_log().back().k + 1;
  std::this_thread::sleep_for(1s);
  h.pump();
  EXPECT_EQ(h.applied_log().size(), applied) << "the plant went on without a command writer";
  int repeats = 0;
  for (const auto& p : h.profile_log())
    if (p.k == waiting && p.repeat) ++repeats;
  EXPECT_GE(repeats, 3) << "Profile " << waiting << " was not re-published";
  const std::size_t mark = h.log_size();
  EXPECT_TRUE(h.wait_status(
                  [](const StatusRecord& x) {
                    return x.component == "svd" && x.kind == cdlab_msg_STATUS_HEARTBEAT;
                  },
                  2s, mark) &&
              h.found().state == "standby");

  const auto stop_plant = h.answer("plant", h.send(cdlab_msg_CONTROL_STOP, "plant"));
  ASSERT_TRUE(stop_plant) << h.dump_log();
  EXPECT_EQ(stop_plant->kind, cdlab_msg_STATUS_READY) << stop_plant->detail;
  EXPECT_EQ(stop_plant->state, "idle");
  std::this_thread::sleep_for(300ms);
  h.pump();
  const std::size_t profiles = h.profile_log().size();
  std::this_thread::sleep_for(1s);
  h.pump();
  EXPECT_EQ(h.profile_log().size(), profiles) << "an idle plant published Profiles";
  // STOP "*" (the end of every run) is answered by everyone.
  ASSERT_TRUE(h.all_ready(nodes.ids(), h.send(cdlab_msg_CONTROL_STOP, "*")));
  nodes.shutdown(h);
}

// (d) An exception in a handler is a FAULT "<call>: <reason>" and the node stays up: a
// scenario whose [controllers.qpf] is invalid, a scenario that is not TOML; then a good RESET
// works. Controls of another run are refused (addressed to the node) or ignored ("*"); a verb
// a controller does not implement is refused when addressed to it and READY "nothing to do"
// for "*".
TEST(ControllerNode, HandlerExceptionsAreFaultsAndTheNodeStaysUp) {
  const std::string toml = scenario_text("paper-5x5-table1");
  const config::Scenario s = config::parse_scenario(toml, "paper-5x5-table1");
  std::string bad_beta = toml;
  const std::string key = "beta = 1e-6";
  const auto at = bad_beta.find(key);
  ASSERT_NE(at, std::string::npos);
  bad_beta.replace(at, key.size(), "beta = 0.0");

  Harness h("ctrl-exceptions");
  Nodes nodes(s, false);
  ASSERT_TRUE(h.wait_up(nodes.ids(), 15s)) << h.dump_log();
  const auto r1 = h.reset(bad_beta, 1, "svd", "CS-1", true, false);
  const auto q1 = h.answer("qpf", r1);
  ASSERT_TRUE(q1) << h.dump_log();
  EXPECT_EQ(q1->kind, cdlab_msg_STATUS_FAULT);
  EXPECT_EQ(q1->detail.rfind("RESET: ", 0), 0u) << q1->detail;
  EXPECT_TRUE(contains(q1->detail, "controllers.qpf.beta")) << q1->detail;
  EXPECT_TRUE(h.all_ready({"svd", "identifier"}, r1));
  const auto early = h.answer("qpf", h.activate("qpf", 0));
  ASSERT_TRUE(early);
  EXPECT_EQ(early->kind, cdlab_msg_STATUS_FAULT) << "ACTIVATE without a usable RESET";

  const auto r2 = h.reset("[controllers.svd\nlambda = = 1", 1, "svd", "CS-1", true, false);
  for (const char* c : {"identifier", "svd", "qpf"}) {
    const auto a = h.answer(c, r2);
    ASSERT_TRUE(a) << c;
    EXPECT_EQ(a->kind, cdlab_msg_STATUS_FAULT) << c;
    EXPECT_EQ(a->detail.rfind("RESET: ", 0), 0u) << c << ": " << a->detail;
  }
  for (auto* p : {&nodes.identifier, &nodes.svd, &nodes.qpf}) EXPECT_TRUE((*p)->running());

  const std::size_t designs = h.design_count();
  const auto r3 = h.reset(toml, 1, "svd", "CS-1", true, false);
  ASSERT_TRUE(h.all_ready(nodes.ids(), r3));
  for (const char* c : {"svd", "qpf"}) EXPECT_TRUE(h.wait_design(c, 10s, {}, designs)) << c;

  // Another run's ACTIVATE: refused by svd when addressed to it, ignored for "*".
  h.set_run_id("someone-else");
  const auto other = h.answer("svd", h.activate("svd", 0));
  ASSERT_TRUE(other);
  EXPECT_EQ(other->kind, cdlab_msg_STATUS_FAULT);
  EXPECT_TRUE(contains(other->detail, "someone-else")) << other->detail;
  const auto other_all = h.activate("*", 0);
  EXPECT_FALSE(h.answer("svd", other_all, 500ms));
  EXPECT_FALSE(h.answer("qpf", other_all, 1ms));
  h.set_run_id("ctrl-exceptions");

  // Unsupported verbs: START is the plant's.
  const auto start = h.answer("svd", h.start_plant(0), 500ms);
  EXPECT_FALSE(start) << "svd answered a Control for the plant";
  const auto own = h.answer("svd", h.send(cdlab_msg_CONTROL_START, "svd"));
  ASSERT_TRUE(own);
  EXPECT_EQ(own->kind, cdlab_msg_STATUS_FAULT);
  EXPECT_TRUE(contains(own->detail, "not a command of svd")) << own->detail;
  const auto all =
      h.send(cdlab_msg_CONTROL_PAUSE, "*", [](cdlab_msg_Control& c) { c.at_sample = 5; });
  for (const char* c : {"svd", "qpf"}) {
    const auto a = h.answer(c, all);
    ASSERT_TRUE(a) << c;
    EXPECT_EQ(a->kind, cdlab_msg_STATUS_READY) << c << ": " << a->detail;
    EXPECT_TRUE(contains(a->detail, "nothing to do")) << a->detail;
  }
  // A duplicated ACTIVATE: answered twice, the same way.
  send_twice(h, "svd", [&] { return h.activate("svd", 0); });
  for (auto* p : {&nodes.identifier, &nodes.svd, &nodes.qpf}) EXPECT_TRUE((*p)->running());
  nodes.shutdown(h);
}
