// The live model against answers computed independently: sigma by hand, the JSON the page
// reads (its shape), decimation over a long arm, bounds on hostile input, other runs ignored.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "cdlab/dashboard/json_text.hpp"
#include "cdlab/dashboard/live_model.hpp"

using namespace cdlab::dashboard;

namespace {

const std::string kRun = "run-1";

StatusIn orchestrator(const std::string& state, const std::string& detail = {},
                      const std::string& run = kRun) {
  static std::string st, de, ru;  // the views must outlive the call
  st = state;
  de = detail;
  ru = run;
  return {"orchestrator", ru, StatusKind::heartbeat, 0, 0, st, de};
}

RunFacts facts() {
  RunFacts f;
  f.scenario = "paper-5x5";
  f.controllers = {"a", "b"};
  f.arms = {"arm-a", "arm-b"};
  f.sample_time = 0.1;
  f.constraint_sets["CS-1"] = {"CS-1", -1.0, 1.0, 2.0, true};
  return f;
}

/// A model following kRun, in arm "arm-a" with CS-1.
LiveModel started(ModelSettings s = {}) {
  LiveModel m(s);
  m.on_status(orchestrator("running"));
  m.set_run_facts(facts());
  m.on_control({kRun, Verb::reset, "*", "arm-a", "CS-1", 0, {}});
  return m;
}

void profile(LiveModel& m, std::uint64_t k, const std::vector<double>& y,
             const std::vector<double>& clean, const std::string& run = kRun) {
  m.on_profile({run, k, 0.1 * static_cast<double>(k), y, clean, {}, false});
}

}  // namespace

TEST(LiveModel, SigmaAndTwoSigmaAreTheRmsOfTheProfile) {
  LiveModel m = started();
  // sqrt((9 + 16) / 2) = sqrt(12.5); the noise-free one: sqrt((1 + 1) / 2) = 1.
  profile(m, 0, {3.0, -4.0}, {1.0, -1.0});
  const auto j = m.fast_json();
  // Six significant digits reach the page: a relative 5e-6.
  EXPECT_NEAR(j["profile"]["sigma"].get<double>(), std::sqrt(12.5), 5e-6 * std::sqrt(12.5));
  EXPECT_NEAR(j["profile"]["two_sigma"].get<double>(), 2 * std::sqrt(12.5), 1e-5 * std::sqrt(12.5));
  EXPECT_DOUBLE_EQ(j["profile"]["sigma_clean"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["profile"]["two_sigma_clean"].get<double>(), 2.0);
  EXPECT_EQ(j["profile"]["y"], nlohmann::json::parse("[3.0, -4.0]"));
  EXPECT_EQ(j["k"], 0);
  const auto slow = m.slow_json();
  EXPECT_EQ(slow["trend"]["k"], nlohmann::json::parse("[0]"));
  EXPECT_NEAR(slow["trend"]["sigma"][0].get<double>(), std::sqrt(12.5), 5e-6 * std::sqrt(12.5));
  EXPECT_NEAR(slow["trend"]["two_sigma"][0].get<double>(), 2 * std::sqrt(12.5),
              1e-5 * std::sqrt(12.5));
}

TEST(LiveModel, FastJsonHasTheShapeThePageReads) {
  LiveModel m = started();
  profile(m, 0, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
  // u = (1, 0, 0.5): periodic bending rows u_{i-1} - 2u_i + u_{i+1} = (-1.5, 1.5, -1.5+... )
  //   i=0: 0.5 - 2 + 0 = -1.5; i=1: 1 - 0 + 0.5 = 1.5; i=2: 0 - 1 + 1 = 0.
  const std::vector<double> u{1.0, 0.0, 0.5};
  m.on_applied({kRun, 0, "a", u, 1, ""});
  const auto j = m.fast_json();
  for (const char* key :
       {"type", "version", "run_id", "scenario", "arm", "k", "t", "controller", "orchestrator",
        "plant_state", "paused", "applied", "profile", "actuators"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["type"], "fast");
  EXPECT_EQ(j["run_id"], kRun);
  EXPECT_EQ(j["arm"], "arm-a");
  EXPECT_EQ(j["controller"], "a");
  EXPECT_EQ(j["applied"]["flags"], 1);
  EXPECT_EQ(j["actuators"]["u"], nlohmann::json::parse("[1.0, 0.0, 0.5]"));
  EXPECT_EQ(j["actuators"]["bending"], nlohmann::json::parse("[-1.5, 1.5, 0.0]"));
  EXPECT_EQ(j["actuators"]["limits"]["u_min"], -1.0);
  EXPECT_EQ(j["actuators"]["limits"]["u_max"], 1.0);
  EXPECT_EQ(j["actuators"]["limits"]["bend_limit"], 2.0);
  EXPECT_EQ(j["actuators"]["limits"]["name"], "CS-1");
  const auto s = m.slow_json();
  for (const char* key : {"type", "version", "controllers", "arms", "sample_time", "trend", "map",
                          "designs", "events"})
    EXPECT_TRUE(s.contains(key)) << key;
  EXPECT_EQ(s["controllers"], nlohmann::json::parse(R"(["a", "b"])"));
  // Valid JSON text with no raw newline: one SSE data line.
  const std::string text = dump(j);
  EXPECT_EQ(text.find('\n'), std::string::npos);
  EXPECT_EQ(nlohmann::json::parse(text), j);
}

TEST(LiveModel, FlatWebBendingHasInteriorRowsOnly) {
  std::vector<double> out;
  bending_moments(std::vector<double>{1.0, 0.0, 0.5, 0.0}, false, out);
  EXPECT_EQ(out, (std::vector<double>{1.5, -1.0}));
  bending_moments(std::vector<double>{1.0, 0.0}, true, out);
  EXPECT_TRUE(out.empty());
}

TEST(LiveModel, DecimatesALongArmToBoundedTrendMapAndPlot) {
  ModelSettings s;
  s.trend_points = 8;
  s.map_rows = 4;
  s.map_columns = 2;
  s.plot_points = 3;
  LiveModel m = started(s);
  std::vector<double> y(9), clean(9);
  for (std::uint64_t k = 0; k < 1000; ++k) {
    for (std::size_t i = 0; i < y.size(); ++i) y[i] = clean[i] = static_cast<double>(k);
    profile(m, k, y, clean);
  }
  const auto slow = m.slow_json();
  EXPECT_LE(slow["trend"]["k"].size(), 8u);
  EXPECT_EQ(slow["trend"]["stride"], 128);  // 0, 128, ..., 896: 8 points
  EXPECT_EQ(slow["trend"]["k"].back(), 896);
  EXPECT_LE(slow["map"]["rows"].size(), 4u);
  EXPECT_EQ(slow["map"]["rows"][0].size(), 2u);
  EXPECT_EQ(slow["map"]["n"], 9);
  // The row of sample 256 (stride 256: 0, 256, 512, 768) is 256 in both bins.
  EXPECT_EQ(slow["map"]["k"][1], 256);
  EXPECT_EQ(slow["map"]["rows"][1], nlohmann::json::parse("[256, 256]"));
  const auto fast = m.fast_json();
  EXPECT_EQ(fast["profile"]["y"].size(), 3u);
  EXPECT_EQ(fast["profile"]["n"], 9);
  EXPECT_EQ(fast["k"], 999);
}

TEST(LiveModel, IgnoresOtherRunsOversizedAndInconsistentSamples) {
  ModelSettings s;
  s.max_points = 4;
  s.plot_points = 4;
  s.map_columns = 4;
  LiveModel m = started(s);
  profile(m, 0, {1.0}, {1.0});
  const auto before = m.version();
  profile(m, 1, {5.0}, {5.0}, "another-run");       // another run
  profile(m, 2, {1, 2, 3, 4, 5}, {1, 2, 3, 4, 5});  // longer than max_points
  profile(m, 3, {1.0, 2.0}, {1.0});                 // y_clean of another length
  profile(m, 4, {}, {});                            // empty
  profile(m, 0, {9.0}, {9.0});                      // not newer
  const std::vector<double> long_u{1, 2, 3, 4, 5};
  m.on_applied({kRun, 0, "a", long_u, 0, ""});
  m.on_applied({"another-run", 0, "x", std::vector<double>{1.0}, 0, ""});
  EXPECT_EQ(m.version(), before);
  EXPECT_EQ(m.latest_sample(), 0u);
  EXPECT_EQ(m.fast_json()["profile"]["y"], nlohmann::json::parse("[1.0]"));
}

TEST(LiveModel, TextIsCutAndInvalidUtf8StillSerialises) {
  ModelSettings s;
  s.max_text = 16;
  LiveModel m = started(s);
  const std::string bad = "ab\xff\xfe" + std::string(100, 'x');
  m.on_status({"plant", kRun, StatusKind::info, 0, 0, "running", bad});
  const auto& e = m.events().back();
  EXPECT_EQ(e.kind, "info");
  EXPECT_LE(e.detail.size(), 16u + 3u + 20u);  // "plant: " + cut detail + "..."
  const std::string text = dump(m.slow_json());
  EXPECT_FALSE(nlohmann::json::parse(text, nullptr, false).is_discarded());
  EXPECT_NE(text.find("\xEF\xBF\xBD"), std::string::npos);  // U+FFFD
}

TEST(LiveModel, EventsAreBoundedAndRecordPhasesSwapsFaultsFailovers) {
  ModelSettings s;
  s.max_events = 5;
  LiveModel m = started(s);
  m.on_control({kRun, Verb::activate, "b", {}, {}, 300, {}});
  m.on_status({"orchestrator", kRun, StatusKind::fault, (1ull << 40) + 7, 0, "running",
               "sample 3 has passed"});
  m.on_status(orchestrator("running", "failover: a died; hot standby took over"));
  m.on_status({"plant", kRun, StatusKind::fault, 0, 0, "fault", "CVode failed"});
  std::vector<std::string> kinds;
  for (const auto& e : m.events()) kinds.push_back(e.kind);
  EXPECT_EQ(kinds, (std::vector<std::string>{"phase", "swap", "refused", "failover", "fault"}));
  for (int i = 0; i < 20; ++i) m.note("request", "n " + std::to_string(i));
  EXPECT_EQ(m.events().size(), 5u);
  EXPECT_EQ(m.events().back().detail, "n 19");
  EXPECT_GT(m.events().back().seq, m.events().front().seq);
}

TEST(LiveModel, ANewRunStartsAfreshAndDesignsAreBounded) {
  ModelSettings s;
  s.max_controllers = 2;
  s.max_facts = 1;
  s.max_fact_values = 2;
  LiveModel m = started(s);
  profile(m, 0, {1.0}, {1.0});
  const std::vector<double> lambda{1.0, 2.0, 3.0};
  const std::vector<FactIn> f{{"lambda", "", "time", lambda}, {"mu", "", "1", lambda}};
  m.on_design({kRun, "a", "kind-a", "identification", "identified", 1, f});
  m.on_design({kRun, "b", "kind-b", "identification", "identified", 1, f});
  m.on_design({kRun, "c", "kind-c", "identification", "identified", 1, f});  // a third: no room
  m.on_design({"another-run", "d", "kind-d", "x", "identified", 1, f});
  auto d = m.slow_json()["designs"];
  EXPECT_EQ(d.size(), 2u);
  EXPECT_EQ(d["a"]["facts"].size(), 1u);
  EXPECT_EQ(d["a"]["facts"][0]["values"], nlohmann::json::parse("[1.0, 2.0]"));
  EXPECT_EQ(d["a"]["facts"][0]["values_total"], 3);
  EXPECT_EQ(d["a"]["kind"], "kind-a");
  // Another orchestrator starting a run on the partition: followed, the old state gone.
  m.on_status(orchestrator("starting", "", "run-2"));
  EXPECT_EQ(m.run_id(), "run-2");
  EXPECT_FALSE(m.latest_sample());
  EXPECT_TRUE(m.slow_json()["designs"].empty());
  // A finished orchestrator of yet another run is not followed.
  m.on_status(orchestrator("finished", "", "run-3"));
  EXPECT_EQ(m.run_id(), "run-2");
}

TEST(LiveModel, SettingsAreValidatedAtConstruction) {
  ModelSettings s;
  s.trend_points = 1;
  EXPECT_THROW(LiveModel{s}, std::invalid_argument);
  s = {};
  s.plot_points = 0;
  EXPECT_THROW(LiveModel{s}, std::invalid_argument);
  s = {};
  s.max_points = 10;
  s.plot_points = 11;
  try {
    LiveModel m{s};
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("plot_points"), std::string::npos);
  }
}

TEST(JsonText, RoundsToSixDigitsAndNonFiniteIsNull) {
  EXPECT_EQ(rounded_value(0.123456789).dump(), "0.123457");
  EXPECT_EQ(rounded_value(std::nan("")), nullptr);
  EXPECT_EQ(rounded_value(INFINITY), nullptr);
  EXPECT_EQ(rounded_value(1e-300).get<double>(), 1e-300);
}
