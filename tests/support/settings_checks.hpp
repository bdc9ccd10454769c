#pragma once
// Settings-table checks of a plug-in controller (settings_table.hpp, controller.hpp's
// ControllerContext and ControllerRegistry), shared by the controller unit tests (header only,
// target cdlab_test_support).

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "cdlab/core/controller.hpp"
#include "cdlab/core/settings_table.hpp"

namespace cdlab::test {

/// The context the registry hands a controller: instance name, n, Ts and its settings table.
inline core::ControllerContext controller_context(std::string name, int n, double sample_time,
                                                  core::SettingsTable settings = {}) {
  core::ControllerContext ctx;
  ctx.name = std::move(name);
  ctx.n = n;
  ctx.sample_time = sample_time;
  ctx.settings = std::move(settings);
  return ctx;
}

/// The key() of the core::SettingError that f() throws, or "" when it throws none.
template <class F>
std::string setting_error_key(F&& f) {
  try {
    f();
  } catch (const core::SettingError& e) {
    return e.key();
  }
  return "";
}

/// One bad value of one setting: the table key and the value.
using BadSetting = std::pair<std::string, core::SettingsTable::Value>;

/// For each (key, value), read(t) of a table t holding only that entry throws a
/// core::SettingError under that key.
template <class Read>
void expect_each_refused_under_its_key(const std::vector<BadSetting>& bad, Read read) {
  for (const auto& [key, value] : bad) {
    core::SettingsTable t;
    t.set(key, value);
    EXPECT_EQ(setting_error_key([&] { read(t); }), key) << key;
  }
}

/// A registry with `kind` registered from T's context constructor builds it from `ctx`, and
/// refuses ctx plus the setting `unknown` (a key T does not read) under that key.
template <class T>
void expect_registry_refuses_unknown_key(const std::string& kind,
                                         const core::ControllerContext& ctx,
                                         const std::string& unknown) {
  core::ControllerRegistry registry;
  registry.add(kind, kind + " controller", core::ControllerRegistry::factory_of<T>());
  EXPECT_EQ(registry.make(kind, ctx)->name(), kind);
  core::ControllerContext typo = ctx;
  typo.settings.set(unknown, 1.0);
  EXPECT_EQ(setting_error_key([&] { registry.make(kind, typo); }), unknown);
}

}  // namespace cdlab::test
