// cdlab-scenario-doc: prints the scenario format's reference (docs/SCENARIO.md) or its JSON
// Schema, both generated from the key declarations (config/scenario_keys.hpp) and the shipped
// controllers' settings declarations (the same functions as `cdlab schema`).
#include <cstring>
#include <iostream>

#include "cdlab/config/scenario_reference.hpp"
#include "cdlab/controllers/builtin.hpp"

int main(int argc, char** argv) {
  const char* usage =
      "usage: cdlab-scenario-doc --markdown | --schema\n"
      "  --markdown  the key reference (docs/SCENARIO.md)\n"
      "  --schema    the JSON Schema of the scenario format (docs/scenario.schema.json)\n";
  if (argc != 2) {
    std::cerr << usage;
    return 2;
  }
  const auto& kinds = cdlab::controllers::builtin_controllers();
  if (std::strcmp(argv[1], "--markdown") == 0) {
    std::cout << cdlab::config::scenario_reference_markdown(kinds);
  } else if (std::strcmp(argv[1], "--schema") == 0) {
    std::cout << cdlab::config::scenario_json_schema(kinds).dump(2) << "\n";
  } else if (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    std::cout << usage;
  } else {
    std::cerr << usage;
    return 2;
  }
  return std::cout.good() ? 0 : 1;
}
