// The shipped controllers' settings declarations (core::KeyDecl, one per key) against what
// each controller really reads and refuses: every declared key is read (none is refused as
// unknown), every undeclared one is refused, every declared bound and choice is the one the
// controller enforces, and the schema and reference are printed from the same declarations.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "cdlab/config/scenario_reference.hpp"
#include "cdlab/controllers/builtin.hpp"

namespace {

using cdlab::core::ControllerContext;
using cdlab::core::ControllerRegistry;
using cdlab::core::KeyDecl;
using cdlab::core::KeyType;
using cdlab::core::SettingError;
using cdlab::core::SettingsTable;

ControllerContext context_with(const std::string& key, SettingsTable::Value v) {
  ControllerContext ctx{.name = "c", .n = 5, .sample_time = 0.1, .settings = {}};
  ctx.settings.set(key, std::move(v));
  return ctx;
}

// A value the declaration admits: its default, or a choice, or inside its bounds.
SettingsTable::Value admitted(const KeyDecl& k) {
  switch (k.type) {
    case KeyType::integer:
      return static_cast<std::int64_t>(k.default_number);
    case KeyType::string:
      return std::string(k.choices.back());
    default:
      if (k.has_lo() && k.has_hi()) return (k.lo + k.hi) / 2;
      return k.default_number;
  }
}

// The refusal of `v` for key k: its message, "" when the controller accepted it.
std::string refusal(const std::string& kind, const std::string& key, SettingsTable::Value v) {
  try {
    (void)cdlab::controllers::builtin_controllers().make(kind, context_with(key, std::move(v)));
  } catch (const SettingError& e) {
    EXPECT_EQ(e.key(), key) << e.what();
    return e.what();
  }
  return {};
}

TEST(ControllerSettings, EveryShippedKindDeclaresItsSettings) {
  const auto& r = cdlab::controllers::builtin_controllers();
  for (const std::string kind : {"svd", "qpf", "loopshaping"}) {
    ASSERT_NE(r.find(kind), nullptr) << kind;
    EXPECT_FALSE(r.find(kind)->settings.empty()) << kind;
  }
}

TEST(ControllerSettings, EveryDeclaredKeyIsReadAndAnUndeclaredOneRefused) {
  const auto& r = cdlab::controllers::builtin_controllers();
  for (const std::string& kind : r.kinds()) {
    for (const KeyDecl* k : r.find(kind)->settings) {
      const std::string key(k->leaf());
      EXPECT_EQ(refusal(kind, key, admitted(*k)), "") << kind << "." << key;
    }
    EXPECT_NE(refusal(kind, "alhpa", 0.5).find("unknown setting"), std::string::npos) << kind;
  }
}

TEST(ControllerSettings, EveryDeclaredBoundIsTheControllersAndNamesKeyAndValue) {
  const auto& r = cdlab::controllers::builtin_controllers();
  int bounds_checked = 0;
  for (const std::string& kind : r.kinds()) {
    for (const KeyDecl* k : r.find(kind)->settings) {
      const std::string key(k->leaf());
      const std::string where = kind + "." + key;
      if (k->type == KeyType::number) {
        // Just inside each bound is accepted (the controller's rule is the declared one) ...
        if (k->has_lo()) {
          const double in = k->lo_open ? std::nextafter(k->lo, k->hi) : k->lo;
          // Rules against another setting beside the bound: mu_margin < mu_target, omega_max >
          // omega_min (the defaults of the other would refuse the value just inside).
          const bool cross = key == "mu_margin" || key == "mu_target" || key == "omega_max";
          if (!cross) {
            EXPECT_EQ(refusal(kind, key, in), "") << where;
          }
          const double out = k->lo_open ? k->lo : std::nextafter(k->lo, -INFINITY);
          const std::string m = refusal(kind, key, out);
          EXPECT_NE(m.find(key + ": must be"), std::string::npos) << where << ": " << m;
          EXPECT_NE(m.find("got "), std::string::npos) << where << ": " << m;
          ++bounds_checked;
        }
        if (k->has_hi()) {
          const double in = k->hi_open ? std::nextafter(k->hi, k->lo) : k->hi;
          EXPECT_EQ(refusal(kind, key, in), "") << where;
          const double out = k->hi_open ? k->hi : std::nextafter(k->hi, INFINITY);
          EXPECT_NE(refusal(kind, key, out).find(key + ": must be"), std::string::npos) << where;
          ++bounds_checked;
        }
        EXPECT_NE(refusal(kind, key, std::string("1")).find("must be a number"), std::string::npos)
            << where;
      } else if (k->type == KeyType::integer) {
        const auto lo = static_cast<std::int64_t>(k->lo);
        EXPECT_EQ(refusal(kind, key, lo), "") << where;
        EXPECT_EQ(refusal(kind, key, lo - 1),
                  key + ": must be >= " + std::to_string(lo) + ", got " + std::to_string(lo - 1))
            << where;
        // Beyond int: refused, not wrapped into a valid count.
        EXPECT_NE(refusal(kind, key, std::int64_t{1} << 40), "") << where;
        EXPECT_NE(refusal(kind, key, 2.5).find("must be an integer"), std::string::npos) << where;
        ++bounds_checked;
      } else if (k->type == KeyType::string) {
        for (const auto c : k->choices) {
          EXPECT_EQ(refusal(kind, key, std::string(c)), "") << where;
        }
        const std::string m = refusal(kind, key, std::string("dynamic"));
        EXPECT_NE(m.find("\"dynamic\""), std::string::npos) << where << ": " << m;
        EXPECT_NE(m.find(std::string(k->choices.front())), std::string::npos) << where << ": " << m;
      }
    }
  }
  EXPECT_GE(bounds_checked, 25);
}

TEST(ControllerSettings, AnOutOfBoundsAlphaReadsInTheDeclarationsWords) {
  EXPECT_EQ(refusal("qpf", "alpha", 1.5), "alpha: must be in (0, 1], got 1.5");
  EXPECT_EQ(refusal("qpf", "alpha", 0.0), "alpha: must be in (0, 1], got 0");
  EXPECT_EQ(refusal("loopshaping", "gain_margin", 1.0), "gain_margin: must be > 1, got 1");
}

TEST(ControllerSettings, TheRegistryRefusesASettingDeclaredTwice) {
  static constexpr KeyDecl a{.path = "gain", .type = KeyType::number, .doc = "a"};
  static constexpr KeyDecl b{.path = "gain", .type = KeyType::number, .doc = "b"};
  static constexpr const KeyDecl* twice[] = {&a, &b};
  static constexpr const KeyDecl* once[] = {&a};
  ControllerRegistry r;
  const auto factory = [](const ControllerContext&) {
    return std::unique_ptr<cdlab::core::ControllerCore>();
  };
  EXPECT_THROW(r.add("mine", "", factory, twice), std::invalid_argument);
  EXPECT_NO_THROW(r.add("mine", "", factory, once));
  ASSERT_EQ(r.find("mine")->settings.size(), 1u);
}

TEST(ControllerSettings, TheKindsTableSchemaIsClosedOverItsDeclarations) {
  const auto& r = cdlab::controllers::builtin_controllers();
  const auto schema = cdlab::config::controller_table_schema(*r.find("qpf"));
  EXPECT_EQ(schema["additionalProperties"], false);
  EXPECT_EQ(schema["properties"]["alpha"]["exclusiveMinimum"], 0.0);
  EXPECT_EQ(schema["properties"]["alpha"]["maximum"], 1.0);
  EXPECT_EQ(schema["properties"]["beta"]["default"], 1e-6);
  EXPECT_TRUE(schema["properties"].contains("strength"));    // the run's keys too
  EXPECT_FALSE(schema["properties"].contains("gain_path"));  // an SVD setting
  // A kind without declarations admits any key.
  ControllerRegistry open;
  open.add("mine", "",
           [](const ControllerContext&) { return std::unique_ptr<cdlab::core::ControllerCore>(); });
  EXPECT_EQ(cdlab::config::controller_table_schema(*open.find("mine"))["additionalProperties"],
            true);
  const std::string md = cdlab::config::controller_settings_markdown(*r.find("svd"));
  EXPECT_NE(md.find("| `gain_path` | string | `\"process_dynamics\"` |"), std::string::npos) << md;
}

}  // namespace
