// Settings of the loop-shaping controller: defaults, each bad value names its TOML key, and
// keys the controller does not know are left for the registry to refuse.
#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "cdlab/core/controller.hpp"
#include "cdlab/loopshaping/loopshaping_controller.hpp"
#include "settings_checks.hpp"

namespace cdlab::loopshaping {
namespace {

core::ControllerContext context(core::SettingsTable t = {}) {
  return test::controller_context("ls", 5, 0.1, std::move(t));
}

TEST(LoopShapingSettings, DefaultsAreValid) {
  LoopShapingSettings s;
  EXPECT_NO_THROW(s.validate());
  EXPECT_DOUBLE_EQ(s.lambda_factor, 1.7);
  LoopShapingController c(context());
  EXPECT_EQ(c.name(), "loopshaping");
  EXPECT_DOUBLE_EQ(c.sample_time(), 0.1);
  EXPECT_FALSE(c.has_model());
  EXPECT_TRUE(c.design_report().empty());
}

TEST(LoopShapingSettings, ReadsEveryKeyByItsName) {
  core::SettingsTable t;
  t.set("lambda_factor", 2.5);
  t.set("lambda_floor", 0.2);
  t.set("spatial_bandwidth", 0.3);
  t.set("rolloff_width", 0.25);
  t.set("bandwidth_gain_ratio", 0.1);
  t.set("min_relative_gain", std::int64_t{0});  // an integer is accepted as a number
  t.set("gain_margin", 3.0);
  t.set("fourier_min_n", std::int64_t{16});
  const LoopShapingSettings s = settings_from(t);
  EXPECT_TRUE(t.unread().empty());
  EXPECT_DOUBLE_EQ(s.lambda_factor, 2.5);
  EXPECT_DOUBLE_EQ(s.lambda_floor, 0.2);
  EXPECT_DOUBLE_EQ(s.spatial_bandwidth, 0.3);
  EXPECT_DOUBLE_EQ(s.rolloff_width, 0.25);
  EXPECT_DOUBLE_EQ(s.bandwidth_gain_ratio, 0.1);
  EXPECT_DOUBLE_EQ(s.min_relative_gain, 0.0);
  EXPECT_DOUBLE_EQ(s.gain_margin, 3.0);
  EXPECT_EQ(s.fourier_min_n, 16);
}

TEST(LoopShapingSettings, EachBadValueNamesItsKey) {
  const std::vector<test::BadSetting> bad = {
      {"lambda_factor", -0.1},       {"lambda_factor", std::string("fast")},
      {"lambda_floor", -1.0},        {"spatial_bandwidth", -0.01},
      {"spatial_bandwidth", 1.5},    {"rolloff_width", 0.0},
      {"rolloff_width", 1.01},       {"bandwidth_gain_ratio", 0.0},
      {"bandwidth_gain_ratio", 1.0}, {"min_relative_gain", -1e-3},
      {"min_relative_gain", 1.0},    {"gain_margin", 1.0},
      {"gain_margin", true},         {"fourier_min_n", std::int64_t{0}},
      {"fourier_min_n", 64.0},  // not an integer
  };
  test::expect_each_refused_under_its_key(
      bad, [](const core::SettingsTable& t) { LoopShapingController c(context(t)); });
}

TEST(LoopShapingSettings, ValidateNamesTheField) {
  LoopShapingSettings s;
  s.gain_margin = 0.5;
  EXPECT_EQ(test::setting_error_key([&] { s.validate(); }), "gain_margin");
}

TEST(LoopShapingSettings, UnknownKeyIsLeftUnreadAndTheRegistryRefusesIt) {
  core::SettingsTable t;
  t.set("lambda_factor", 2.0);
  t.set("lamda_factor", 1.0);  // misspelt
  const core::ControllerContext ctx = context(t);
  LoopShapingController c(ctx);
  EXPECT_DOUBLE_EQ(c.settings().lambda_factor, 2.0);
  EXPECT_EQ(ctx.settings.unread(), std::vector<std::string>{"lamda_factor"});

  core::SettingsTable good;
  good.set("lambda_factor", 2.0);
  test::expect_registry_refuses_unknown_key<LoopShapingController>("loopshaping", context(good),
                                                                   "lamda_factor");
}

TEST(LoopShapingSettings, BadContextIsRefused) {
  core::ControllerContext ctx = context();
  ctx.sample_time = 0.0;
  EXPECT_THROW(LoopShapingController{ctx}, std::invalid_argument);
  ctx.sample_time = 0.1;
  ctx.n = -1;
  EXPECT_THROW(LoopShapingController{ctx}, std::invalid_argument);
}

}  // namespace
}  // namespace cdlab::loopshaping
