// Fuzz target: scenario text as it arrives in a Control RESET or a file given to `cdlab check`
// (docs/FUZZING.md): config::parse_scenario, then config::validate_controllers with the
// built-in kinds (every instance built with each constraint set it is used with). Both promise
// ScenarioError for anything they refuse; any other exception, a crash or a hang is a finding.
//
// The text is parsed as a component parses a RESET's (FileAccess::none): plant.matrix_file must
// then be refused without touching the filesystem, so the fuzzer cannot make the parser read a
// path of its choice (/dev/zero once hung it); an inline plant.matrix is fuzzed like any key.

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "cdlab/config/controllers.hpp"
#include "cdlab/config/scenario.hpp"
#include "cdlab/controllers/builtin.hpp"

namespace {

[[noreturn]] void broken(const char* stage, const std::exception& e) {
  std::fprintf(stderr, "fuzz_scenario: %s threw something other than ScenarioError: %s\n", stage,
               e.what());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  cdlab::config::Scenario s;
  try {
    s = cdlab::config::parse_scenario(text, "<control>", cdlab::config::FileAccess::none);
  } catch (const cdlab::config::ScenarioError&) {
    return 0;
  } catch (const std::exception& e) {
    broken("parse_scenario", e);
  }
  // Accepted: what the rest of the run relies on.
  if (s.plant.n < 2 || s.plant.n > cdlab::config::limits::kMaxLanes) std::abort();
  if (!s.plant.matrix_file.empty()) std::abort();  // no file named over DDS is ever used
  for (const auto& arm : s.run.arms) {
    (void)s.constraint_set(arm.constraint_set);
    for (const auto& c : s.arm_controllers(arm)) (void)s.controller(c);
  }
  try {
    cdlab::config::validate_controllers(cdlab::controllers::builtin_controllers(), s);
  } catch (const cdlab::config::ScenarioError&) {
    return 0;
  } catch (const std::exception& e) {
    broken("validate_controllers", e);
  }
  return 0;
}
