# Scenario files: TOML -> validated plain structs (docs/DESIGN.md §7). Depends on core only.
add_library(cdlab_config STATIC src/scenario.cpp src/scenario_keys.cpp src/scenario_reference.cpp
            src/controllers.cpp src/true_model.cpp)
target_include_directories(cdlab_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_config PUBLIC cdlab_core nlohmann_json::nlohmann_json PRIVATE tomlplusplus::tomlplusplus cdlab_options)
target_compile_definitions(cdlab_config PRIVATE
  CDLAB_SOURCE_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/scenarios")

# Prints docs/SCENARIO.md (--markdown) or the scenario JSON Schema (--schema) from the key
# declarations and the shipped controllers' settings declarations (hence cdlab_controllers; the
# library itself depends on core only and takes the kinds as an argument); tests/config checks
# the checked-in copies against it.
add_executable(cdlab-scenario-doc tools/scenario_doc.cpp)
target_link_libraries(cdlab-scenario-doc PRIVATE cdlab_config cdlab_controllers cdlab_options)
install(TARGETS cdlab-scenario-doc RUNTIME DESTINATION bin)
