// SvdSettings from a scenario's [controllers.NAME] table (settings_from) and validate()'s
// SettingError keys: each field is read by its own name, a bad value is refused under that
// name, an unknown key is left for the registry to refuse.
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "cdlab/core/controller.hpp"
#include "cdlab/core/settings_table.hpp"
#include "cdlab/svd/settings.hpp"
#include "cdlab/svd/svd_controller.hpp"
#include "settings_checks.hpp"

namespace cdlab::svd {
namespace {

using core::SettingError;
using core::SettingsTable;

void expect_same(const SvdSettings& a, const SvdSettings& b) {
  EXPECT_EQ(a.sample_time, b.sample_time);
  EXPECT_EQ(a.lambda_min_factor, b.lambda_min_factor);
  EXPECT_EQ(a.lambda_floor, b.lambda_floor);
  EXPECT_EQ(a.lambda_max_factor, b.lambda_max_factor);
  EXPECT_EQ(a.lambda_rel_tol, b.lambda_rel_tol);
  EXPECT_EQ(a.mu_target, b.mu_target);
  EXPECT_EQ(a.mu_margin, b.mu_margin);
  EXPECT_EQ(a.input_weight.k, b.input_weight.k);
  EXPECT_EQ(a.input_weight.a, b.input_weight.a);
  EXPECT_EQ(a.input_weight.b, b.input_weight.b);
  EXPECT_EQ(a.input_weight.c, b.input_weight.c);
  EXPECT_EQ(a.gain_path, b.gain_path);
  EXPECT_EQ(a.omega_min, b.omega_min);
  EXPECT_EQ(a.omega_max, b.omega_max);
  EXPECT_EQ(a.points_per_decade, b.points_per_decade);
  EXPECT_EQ(a.omega_rel_tol, b.omega_rel_tol);
  EXPECT_EQ(a.anti_windup, b.anti_windup);
  EXPECT_EQ(a.tracking_time, b.tracking_time);
  EXPECT_EQ(a.fourier_min_n, b.fourier_min_n);
  EXPECT_EQ(a.setpoint.size(), b.setpoint.size());
}

TEST(SvdSettingsFrom, EmptyTableGivesTheDefaults) {
  const SettingsTable t;
  expect_same(settings_from(t, 0.1), SvdSettings{});
  SvdSettings other_ts;
  other_ts.sample_time = 0.25;
  expect_same(settings_from(t, 0.25), other_ts);  // sample_time from the caller
}

TEST(SvdSettingsFrom, EveryFieldIsReadByItsName) {
  SettingsTable t;
  t.set("lambda_min_factor", 2.5);
  t.set("lambda_floor", 0.01);
  t.set("lambda_max_factor", 500.0);
  t.set("lambda_rel_tol", 1e-3);
  t.set("mu_target", 0.9);
  t.set("mu_margin", 1e-3);
  t.set("input_weight_k", 0.2);
  t.set("input_weight_a", 0.5);
  t.set("input_weight_b", 0.04);
  t.set("input_weight_c", 2.0);
  t.set("gain_path", std::string("static_gain"));
  t.set("omega_min", 1e-3);
  t.set("omega_max", std::int64_t{1000});  // an integer is a number too
  t.set("points_per_decade", std::int64_t{25});
  t.set("omega_rel_tol", 1e-6);
  t.set("anti_windup", std::string("none"));
  t.set("tracking_time", 0.7);
  t.set("fourier_min_n", std::int64_t{16});
  const SvdSettings s = settings_from(t, 0.05);
  EXPECT_TRUE(t.unread().empty());
  EXPECT_EQ(s.sample_time, 0.05);
  EXPECT_EQ(s.lambda_min_factor, 2.5);
  EXPECT_EQ(s.lambda_floor, 0.01);
  EXPECT_EQ(s.lambda_max_factor, 500.0);
  EXPECT_EQ(s.lambda_rel_tol, 1e-3);
  EXPECT_EQ(s.mu_target, 0.9);
  EXPECT_EQ(s.mu_margin, 1e-3);
  EXPECT_EQ(s.input_weight.k, 0.2);
  EXPECT_EQ(s.input_weight.a, 0.5);
  EXPECT_EQ(s.input_weight.b, 0.04);
  EXPECT_EQ(s.input_weight.c, 2.0);
  EXPECT_EQ(s.gain_path, GainPathDynamics::static_gain);
  EXPECT_EQ(s.omega_min, 1e-3);
  EXPECT_EQ(s.omega_max, 1000.0);
  EXPECT_EQ(s.points_per_decade, 25);
  EXPECT_EQ(s.omega_rel_tol, 1e-6);
  EXPECT_EQ(s.anti_windup, AntiWindup::none);
  EXPECT_EQ(s.tracking_time, 0.7);
  EXPECT_EQ(s.fourier_min_n, 16);
  EXPECT_EQ(s.setpoint.size(), 0);

  SettingsTable words;  // the other spelling of each enum
  words.set("gain_path", std::string("process_dynamics"));
  words.set("anti_windup", std::string("back_calculation"));
  const SvdSettings w = settings_from(words, 0.1);
  EXPECT_EQ(w.gain_path, GainPathDynamics::process_dynamics);
  EXPECT_EQ(w.anti_windup, AntiWindup::back_calculation);
}

TEST(SvdSettingsFrom, BadValueIsRefusedUnderItsKey) {
  const std::vector<test::BadSetting> bad = {
      {"lambda_min_factor", -0.1},
      {"lambda_min_factor", std::string("fast")},  // wrong type: the table's own check
      {"lambda_floor", 0.0},
      {"lambda_max_factor", -1.0},
      {"lambda_rel_tol", 1.0},
      {"lambda_rel_tol", 0.0},
      {"mu_target", 0.0},
      {"mu_margin", 1.0},  // >= mu_target
      {"mu_margin", -1e-6},
      {"input_weight_k", -0.3},
      {"input_weight_a", -0.1},
      {"input_weight_b", -0.02},
      {"input_weight_c", 0.0},
      {"gain_path", std::string("dynamic")},
      {"gain_path", 1.0},
      {"omega_min", 0.0},
      {"omega_max", 1e-5},  // below omega_min
      {"points_per_decade", std::int64_t{1}},
      {"points_per_decade", 40.5},                   // not an integer
      {"points_per_decade", std::int64_t{1} << 40},  // beyond int
      {"omega_rel_tol", 0.5},
      {"anti_windup", std::string("clamp")},
      {"tracking_time", true},
      {"fourier_min_n", std::int64_t{0}},
  };
  test::expect_each_refused_under_its_key(bad,
                                          [](const SettingsTable& t) { settings_from(t, 0.1); });
  for (const double ts : {0.0, -0.1})
    EXPECT_EQ(test::setting_error_key([&] { settings_from(SettingsTable{}, ts); }), "sample_time");

  SettingsTable t;
  t.set("gain_path", std::string("dynamic"));
  try {
    settings_from(t, 0.1);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {  // SettingError is one
    EXPECT_NE(std::string(e.what()).find("\"dynamic\""), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("static_gain"), std::string::npos) << e.what();
  }
}

TEST(SvdSettingsFrom, UnknownKeysStayUnread) {
  SettingsTable t;
  t.set("lambda_min_factr", 2.0);  // misspelt
  t.set("sample_time", 0.5);       // the plant's, not a controller setting
  t.set("setpoint", std::vector<double>{0.0, 0.0});
  t.set("mu_target", 1.0);
  const SvdSettings s = settings_from(t, 0.1);
  EXPECT_EQ(s.sample_time, 0.1);
  EXPECT_EQ(s.lambda_min_factor, SvdSettings{}.lambda_min_factor);
  EXPECT_EQ(s.setpoint.size(), 0);
  std::vector<std::string> left = t.unread();
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"lambda_min_factr", "sample_time", "setpoint"}));
  try {
    t.reject_unknown();
    FAIL() << "no throw";
  } catch (const SettingError& e) {
    EXPECT_EQ(e.key(), "lambda_min_factr");
  }
}

TEST(SvdSettingsValidate, SettingErrorKeyIsTheFieldName) {
  auto key_of = [](const SvdSettings& s) { return test::setting_error_key([&] { s.validate(); }); };
  SvdSettings s;
  EXPECT_EQ(key_of(s), "");
  s.input_weight.k = -1.0;
  EXPECT_EQ(key_of(s), "input_weight_k");
  s = {};
  s.input_weight.c = 0.0;
  EXPECT_EQ(key_of(s), "input_weight_c");
  s = {};
  s.omega_max = s.omega_min;
  EXPECT_EQ(key_of(s), "omega_max");
  s = {};
  s.setpoint = Eigen::VectorXd::Constant(3, std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(key_of(s), "setpoint");
  s = {};
  s.sample_time = -0.1;
  try {
    s.validate();
    FAIL() << "no throw";
  } catch (const SettingError& e) {
    EXPECT_EQ(e.key(), "sample_time");
    EXPECT_EQ(std::string(e.what()), "sample_time: must be finite and > 0, got -0.1");
  }
}

TEST(SvdPlugin, ContextConstructorAndRegistry) {
  core::ControllerContext ctx = test::controller_context("svd_a", 5, 0.2);
  ctx.settings.set("lambda_min_factor", 2.0);
  const SvdController c(ctx);
  EXPECT_EQ(c.name(), "svd");
  EXPECT_EQ(c.settings().sample_time, 0.2);
  EXPECT_EQ(c.settings().lambda_min_factor, 2.0);
  EXPECT_FALSE(c.has_model());
  EXPECT_TRUE(c.design_report().empty());

  core::ControllerContext bad = ctx;
  bad.settings.set("lambda_floor", 0.0);
  EXPECT_THROW(SvdController{bad}, SettingError);

  test::expect_registry_refuses_unknown_key<SvdController>("svd", ctx, "lambda_min_factr");
}

}  // namespace
}  // namespace cdlab::svd
