// cdlab-plant and cdlab-controller started with --timeline FILE (the benchmarking aid of
// bench_timeline, bench/README.md): in a lockstep arm each writes, at its exit, a timeline that
// reads back (dds::parse_timeline) with every instant of every sample, in the order of the
// loop within each process, and, since both use CLOCK_MONOTONIC, in causal order across the
// two (a Profile is taken after its write began; a command after its step was done). A path
// that cannot be created is an option error naming --timeline. The test plays the orchestrator.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "cdlab/dds/sample_timeline.hpp"
#include "cdlab/plant/scenario_setup.hpp"
#include "controller_harness.hpp"

using namespace cdlab;
using namespace cdlab::testing;
using dds::TimelineEvent;
using E = dds::TimelineEvent;

namespace {

/// instant[event][k] of one file; fails the test on a duplicate.
std::map<E, std::map<unsigned long long, std::int64_t>> by_event(const dds::TimelineFile& f) {
  std::map<E, std::map<unsigned long long, std::int64_t>> out;
  for (const auto& r : f.records) {
    EXPECT_TRUE(out[r.event].emplace(r.k, r.t_ns).second)
        << f.process << ": " << dds::event_name(r.event) << " of sample " << r.k << " twice";
  }
  return out;
}

dds::TimelineFile read(const std::filesystem::path& p) {
  std::ifstream in(p);
  EXPECT_TRUE(in.good()) << p << " was not written";
  return dds::parse_timeline(in, p.string());
}

}  // namespace

TEST(Timeline, PlantAndControllerWriteWellFormedTimelinesOfALockstepArm) {
  const unsigned long long samples = 60;
  const std::string toml = scenario_text("paper-5x5-table1");
  const config::Scenario s = config::parse_scenario(toml, "paper-5x5-table1");
  const auto dir = std::filesystem::temp_directory_path() /
                   ("cdlab-timeline-test-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto plant_file = dir / "plant.txt", ctrl_file = dir / "svd.txt";

  Harness h("timeline");
  auto plant = start_node("cdlab-plant", {"--timeline", plant_file.string()});
  auto identifier = start_node("cdlab-identifier");
  const config::ControllerSpec& spec = s.controller("svd");
  auto svd = start_node("cdlab-controller",
                        {"--controller", spec.kind, "--id", "svd", "--strength",
                         std::to_string(spec.strength), "--timeline", ctrl_file.string()},
                        "cdlab-controller-svd");
  const std::vector<std::string> ids{"plant", "identifier", "svd"};
  ASSERT_TRUE(h.wait_up(ids, 30s)) << h.dump_log();
  const std::size_t designs = h.design_count();
  ASSERT_TRUE(h.all_ready(ids, h.reset(toml, 3, plant::arm_setup(s, s.run.arms.front()))));
  ASSERT_TRUE(h.wait_design("svd", 20s, {}, designs)) << h.dump_log();
  ASSERT_TRUE(h.all_ready({"svd"}, h.activate("svd", 0)));
  ASSERT_TRUE(h.all_ready({"plant"}, h.start_plant(samples)));
  ASSERT_TRUE(h.wait_applied(samples - 1, 60s)) << h.dump_log();
  // The files are written as the nodes exit.
  h.send(cdlab_msg_CONTROL_SHUTDOWN, "*");
  for (auto* p : {&plant, &identifier, &svd})
    EXPECT_EQ((*p)->wait(10s), std::optional<int>(0)) << (*p)->name();

  const dds::TimelineFile pf = read(plant_file);
  const dds::TimelineFile cf = read(ctrl_file);
  EXPECT_EQ(pf.process, "plant");
  EXPECT_EQ(cf.process, "controller");
  EXPECT_EQ(pf.dropped, 0u);
  EXPECT_EQ(cf.dropped, 0u);
  auto pt = by_event(pf);
  auto ct = by_event(cf);
  // The plant publishes Profiles 0 .. samples - 1 and applies commands 0 .. samples - 1; it
  // integrates past every sample but the last (the arm ends there).
  const E plant_per_sample[] = {E::profile_write,  E::profile_written, E::plant_wake,
                                E::command_taken,  E::limits_done,     E::applied_write,
                                E::applied_written};
  for (const E e : plant_per_sample) EXPECT_EQ(pt[e].size(), samples) << dds::event_name(e);
  EXPECT_EQ(pt[E::integrated].size(), samples - 1);
  for (const E e : {E::controller_wake, E::profile_taken, E::step_done, E::command_written})
    EXPECT_EQ(ct[e].size(), samples) << dds::event_name(e);
  // Only the node's own events are in its file.
  for (const E e : {E::controller_wake, E::profile_taken, E::step_done, E::command_written,
                    E::orchestrator_wake, E::applied_received, E::profile_received})
    EXPECT_EQ(pt.count(e), 0u) << dds::event_name(e);

  for (unsigned long long k = 0; k < samples; ++k) {
    // Within the plant, in the order of the loop.
    EXPECT_LE(pt[E::profile_write][k], pt[E::profile_written][k]) << k;
    EXPECT_LE(pt[E::plant_wake][k], pt[E::command_taken][k]) << k;
    EXPECT_LE(pt[E::command_taken][k], pt[E::limits_done][k]) << k;
    EXPECT_LE(pt[E::limits_done][k], pt[E::applied_write][k]) << k;
    EXPECT_LE(pt[E::applied_write][k], pt[E::applied_written][k]) << k;
    if (k + 1 < samples) {
      EXPECT_LE(pt[E::applied_written][k], pt[E::integrated][k]) << k;
      EXPECT_LE(pt[E::integrated][k], pt[E::profile_write][k + 1]) << k;
    }
    // Within the controller.
    EXPECT_LE(ct[E::controller_wake][k], ct[E::profile_taken][k]) << k;
    EXPECT_LE(ct[E::profile_taken][k], ct[E::step_done][k]) << k;
    EXPECT_LE(ct[E::step_done][k], ct[E::command_written][k]) << k;
    // Across the two processes, on the one clock: cause before effect.
    EXPECT_LT(pt[E::profile_write][k], ct[E::profile_taken][k]) << k;
    EXPECT_LT(ct[E::step_done][k], pt[E::command_taken][k]) << k;
  }
  std::filesystem::remove_all(dir);
}

TEST(Timeline, AnUncreatableFileIsAnOptionErrorNamingTheFlag) {
  for (const char* exe : {"cdlab-plant", "cdlab-controller"}) {
    std::vector<std::string> extra{"--timeline", "/nonexistent-cdlab-dir/t.txt"};
    if (std::string(exe) == "cdlab-controller")
      extra.insert(extra.begin(), {"--controller", "svd"});
    auto node = start_node(exe, extra, std::string(exe) + "-timeline-bad");
    EXPECT_EQ(node->wait(30s), std::optional<int>(2)) << exe;
    std::ifstream log(std::string(CDLAB_BIN_DIR) + "/" + exe + "-timeline-bad-domain" +
                      std::to_string(CDLAB_TEST_DOMAIN) + ".log");
    const std::string text((std::istreambuf_iterator<char>(log)), {});
    EXPECT_NE(text.find("--timeline /nonexistent-cdlab-dir/t.txt"), std::string::npos)
        << exe << ": " << text;
  }
}
