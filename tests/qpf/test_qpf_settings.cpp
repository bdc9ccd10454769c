// The QPF as a plug-in: QpfSettings from a [controllers.NAME] table (settings_from), the
// context constructor (no constraint set until set_constraints()) and design_report().
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "cdlab/core/controller.hpp"
#include "cdlab/core/disturbance.hpp"
#include "cdlab/core/settings_table.hpp"
#include "qpf_test_support.hpp"
#include "settings_checks.hpp"

namespace cdlab::qpf::test {
namespace {

using core::SettingError;
using core::SettingsTable;

Eigen::VectorXd true5() { return vec({1.0, 0.9, 0.7}); }  // the paper's true 5x5 plant

void expect_same(const QpfSettings& a, const QpfSettings& b) {
  EXPECT_EQ(a.beta, b.beta);
  EXPECT_EQ(a.initial_weight, b.initial_weight);
  EXPECT_EQ(a.violation_tolerance, b.violation_tolerance);
  EXPECT_EQ(a.weight_growth, b.weight_growth);
  EXPECT_EQ(a.weight_cap, b.weight_cap);
  EXPECT_EQ(a.max_resolves, b.max_resolves);
  EXPECT_EQ(a.max_newton_iterations, b.max_newton_iterations);
  EXPECT_EQ(a.boundary_tolerance, b.boundary_tolerance);
  EXPECT_EQ(a.sample_time, b.sample_time);
  EXPECT_EQ(a.lambda_factor, b.lambda_factor);
  EXPECT_EQ(a.alpha, b.alpha);
}

core::ControllerContext context(SettingsTable settings = {}) {
  return cdlab::test::controller_context("qpf", 5, 0.1, std::move(settings));
}

TEST(QpfSettingsFrom, EmptyTableGivesTheDefaults) {
  const SettingsTable t;
  expect_same(settings_from(t, 0.1), QpfSettings{});
  QpfSettings other_ts;
  other_ts.sample_time = 0.5;
  expect_same(settings_from(t, 0.5), other_ts);
  EXPECT_FALSE(settings_from(t, 0.1).alpha.has_value());  // absent: the default formula
}

TEST(QpfSettingsFrom, EveryFieldIsReadByItsName) {
  SettingsTable t;
  t.set("beta", 1e-4);
  t.set("initial_weight", 2.0);
  t.set("violation_tolerance", 1e-3);
  t.set("weight_growth", 4.0);
  t.set("weight_cap", std::int64_t{1000000});  // an integer is a number too
  t.set("max_resolves", std::int64_t{5});
  t.set("max_newton_iterations", std::int64_t{20});
  t.set("boundary_tolerance", 1e-10);
  t.set("lambda_factor", 2.5);
  t.set("alpha", 0.3);
  const QpfSettings s = settings_from(t, 0.2);
  EXPECT_TRUE(t.unread().empty());
  EXPECT_EQ(s.beta, 1e-4);
  EXPECT_EQ(s.initial_weight, 2.0);
  EXPECT_EQ(s.violation_tolerance, 1e-3);
  EXPECT_EQ(s.weight_growth, 4.0);
  EXPECT_EQ(s.weight_cap, 1e6);
  EXPECT_EQ(s.max_resolves, 5);
  EXPECT_EQ(s.max_newton_iterations, 20);
  EXPECT_EQ(s.boundary_tolerance, 1e-10);
  EXPECT_EQ(s.sample_time, 0.2);
  EXPECT_EQ(s.lambda_factor, 2.5);
  ASSERT_TRUE(s.alpha.has_value());
  EXPECT_EQ(*s.alpha, 0.3);
  SettingsTable one;
  one.set("alpha", std::int64_t{1});  // the upper end is allowed
  EXPECT_EQ(settings_from(one, 0.1).alpha, 1.0);
}

TEST(QpfSettingsFrom, BadValueIsRefusedUnderItsKey) {
  const std::vector<cdlab::test::BadSetting> bad = {
      {"beta", 0.0},  // used to pass scenario checking and fail only at the controller
      {"beta", -1e-6},
      {"beta", std::string("small")},  // wrong type: the table's own check
      {"initial_weight", 0.0},
      {"violation_tolerance", -1e-4},
      {"weight_growth", 1.0},
      {"weight_cap", 0.5},  // below initial_weight
      {"max_resolves", std::int64_t{-1}},
      {"max_resolves", 2.5},  // not an integer
      {"max_newton_iterations", std::int64_t{0}},
      {"max_newton_iterations", std::int64_t{1} << 40},  // beyond int
      {"boundary_tolerance", -1.0},
      {"lambda_factor", -1.7},
      {"alpha", 0.0},
      {"alpha", 1.5},
      {"alpha", -0.2},
      {"alpha", false},
  };
  cdlab::test::expect_each_refused_under_its_key(
      bad, [](const SettingsTable& t) { settings_from(t, 0.1); });
  EXPECT_EQ(cdlab::test::setting_error_key([] { settings_from(SettingsTable{}, 0.0); }),
            "sample_time");

  SettingsTable t;
  t.set("beta", 0.0);
  try {
    settings_from(t, 0.1);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {  // SettingError is one
    EXPECT_EQ(std::string(e.what()), "beta: must be > 0, got 0");
  }
}

TEST(QpfSettingsFrom, UnknownKeysStayUnread) {
  SettingsTable t;
  t.set("betta", 1e-3);       // misspelt
  t.set("sample_time", 0.5);  // the plant's, not a controller setting
  t.set("rho0", 1.0);         // the old scenario name of initial_weight
  t.set("weight_growth", 10.0);
  const QpfSettings s = settings_from(t, 0.1);
  EXPECT_EQ(s.sample_time, 0.1);
  EXPECT_EQ(s.beta, QpfSettings{}.beta);
  std::vector<std::string> left = t.unread();
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"betta", "rho0", "sample_time"}));
}

// ---------------------------------------------------------------------------------------------
// Context constructor.

TEST(QpfPlugin, ContextConstructorNeedsConstraintsFirst) {
  QpfController ctrl(context());
  EXPECT_EQ(ctrl.name(), "qpf");
  EXPECT_FALSE(ctrl.has_constraints());
  EXPECT_FALSE(ctrl.has_model());
  EXPECT_TRUE(ctrl.design_report().empty());
  EXPECT_THROW(ctrl.constraints(), std::logic_error);
  const core::ProcessModel model = circulant_model(5, true5());
  try {
    ctrl.set_model(model);
    FAIL() << "set_model without constraints did not throw";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("set_constraints()"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(ctrl.has_model());
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(5);
  Eigen::VectorXd out(5);
  const Eigen::VectorX<bool> lim = Eigen::VectorX<bool>::Constant(5, false);
  try {
    ctrl.step(Eigen::VectorXd::Ones(5), u, lim, out);
    FAIL() << "step without constraints did not throw";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("step() before set_constraints()"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ctrl.start(u), std::logic_error);
  EXPECT_THROW(ctrl.solve(Eigen::VectorXd::Ones(5), u), std::logic_error);

  core::ConstraintSet bad = core::ConstraintSet::cs1();
  bad.u_min = 2.0;
  EXPECT_THROW(ctrl.set_constraints(bad), std::invalid_argument);
  EXPECT_FALSE(ctrl.has_constraints());  // still none

  ctrl.set_constraints(core::ConstraintSet::cs1());
  EXPECT_TRUE(ctrl.has_constraints());
  EXPECT_EQ(ctrl.constraints().name, "CS-1");
  // With constraints but no model: the old behaviour, the input is held.
  ctrl.step(Eigen::VectorXd::Ones(5), u, lim, out);
  EXPECT_EQ(ctrl.last_scan().status, ScanStatus::not_ready);
  ctrl.set_model(model);
  EXPECT_TRUE(ctrl.has_model());
  EXPECT_EQ(ctrl.rows().b.size(), 20);
}

TEST(QpfPlugin, ContextConstructorIsAnOverrideOfTheInterface) {
  std::unique_ptr<core::ControllerCore> c = std::make_unique<QpfController>(context());
  c->set_constraints(core::ConstraintSet::cs2());  // through the base's virtual
  c->set_model(circulant_model(5, true5()));
  const auto& q = dynamic_cast<const QpfController&>(*c);
  EXPECT_EQ(q.constraints().name, "CS-2");
  EXPECT_EQ(q.rows().b(0), 10.0);

  SettingsTable t;
  t.set("beta", 1e-5);
  cdlab::test::expect_registry_refuses_unknown_key<QpfController>("qpf", context(t), "betta");
  core::ControllerRegistry reg;  // a bad value, too, is refused under its key
  reg.add("qpf", "QPF controller", core::ControllerRegistry::factory_of<QpfController>());
  SettingsTable zero;
  zero.set("beta", 0.0);
  EXPECT_EQ(cdlab::test::setting_error_key([&] { reg.make("qpf", context(zero)); }), "beta");
}

// The closed loop of QpfClosedLoop.TightLimitsCommandsSatisfyEveryRow (CS-1 binds, weights
// grow), through the settings constructor and through the context constructor with the
// constraint set given before the model and after it.
TEST(QpfPlugin, ContextConstructorGivesBitIdenticalCommands) {
  const core::ProcessModel model = circulant_model(5, true5());
  core::Rng rng(19970101);
  const Eigen::VectorXd d = core::periodic_ar1(5, 0.8, 3 * 0.12, rng);
  auto loop = [&](QpfController& ctrl) {
    FopdtPlant plant(model.matrix(), d, 1.0, 1.0, 0.1);
    return run_loop(ctrl, plant, 5, 600, /*track_weights=*/true);
  };
  SettingsTable nondefault;
  nondefault.set("initial_weight", 2.0);
  nondefault.set("max_resolves", std::int64_t{6});
  QpfSettings nondefault_settings;
  nondefault_settings.initial_weight = 2.0;
  nondefault_settings.max_resolves = 6;
  for (const auto& [table, settings] :
       {std::pair{SettingsTable{}, QpfSettings{}}, std::pair{nondefault, nondefault_settings}}) {
    QpfController reference(settings, core::ConstraintSet::cs1());
    reference.set_model(model);
    const LoopRecord ref = loop(reference);

    QpfController constraints_first(context(table));
    constraints_first.set_constraints(core::ConstraintSet::cs1());
    constraints_first.set_model(model);
    const LoopRecord a = loop(constraints_first);

    QpfController model_first(context(table));
    model_first.set_constraints(core::ConstraintSet::cs2());
    model_first.set_model(model);
    model_first.set_constraints(core::ConstraintSet::cs1());  // switched after the model
    const LoopRecord b = loop(model_first);

    ASSERT_EQ(ref.u.size(), 600u);
    EXPECT_GT(ref.info.back().largest_weight, settings.initial_weight);  // schedule ran
    for (std::size_t k = 0; k < ref.u.size(); ++k) {
      ASSERT_TRUE(ref.u[k] == a.u[k]) << "constraints first, k = " << k;
      ASSERT_TRUE(ref.u[k] == b.u[k]) << "model first, k = " << k;
      ASSERT_TRUE(ref.rho_after[k] == a.rho_after[k]) << k;
      ASSERT_TRUE(ref.rho_after[k] == b.rho_after[k]) << k;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// design_report().

TEST(QpfPlugin, DesignReport) {
  QpfController ctrl(context());
  EXPECT_TRUE(ctrl.design_report().empty());
  ctrl.set_constraints(core::ConstraintSet::cs1());
  EXPECT_TRUE(ctrl.design_report().empty());  // no model yet
  ctrl.set_model(circulant_model(5, vec({1.0900, 0.9013, 0.6878})));
  core::DesignReport r = ctrl.design_report();
  EXPECT_EQ(r.number("alpha"), ctrl.alpha());
  EXPECT_NEAR(r.number("alpha"), 1.0 - std::exp(-0.1 / 2.7), 1e-15);
  EXPECT_EQ(r.number("beta"), 1e-6);
  EXPECT_EQ(r.number("initial_weight"), 1.0);
  ASSERT_NE(r.find("constraint_set"), nullptr);
  EXPECT_EQ(r.find("constraint_set")->text, "CS-1");
  EXPECT_EQ(r.find("rows")->values, std::vector<double>{20.0});  // 2n min-max + 2n bending

  ctrl.set_constraints(core::ConstraintSet::cs2(/*periodic=*/false));
  r = ctrl.design_report();
  EXPECT_EQ(r.find("constraint_set")->text, "CS-2");
  EXPECT_EQ(r.number("rows"), 16.0);  // flat web: 2 (n - 2) bending rows

  SettingsTable t;
  t.set("alpha", 0.25);
  t.set("beta", 1e-3);
  t.set("initial_weight", 3.0);
  QpfController fixed(context(t));
  fixed.set_constraints(core::ConstraintSet::cs1());
  fixed.set_model(circulant_model(5, true5()));
  r = fixed.design_report();
  EXPECT_EQ(r.number("alpha"), 0.25);
  EXPECT_EQ(r.number("beta"), 1e-3);
  EXPECT_EQ(r.number("initial_weight"), 3.0);
}

}  // namespace
}  // namespace cdlab::qpf::test
