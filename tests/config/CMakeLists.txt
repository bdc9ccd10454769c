add_executable(cdlab_config_tests test_scenario.cpp test_hardening.cpp test_oracle.cpp
               test_scenario_keys.cpp test_controller_settings.cpp)
# cdlab_identifier_setup: the identifier's bump plan, which check must agree with.
target_link_libraries(cdlab_config_tests PRIVATE cdlab_config cdlab_controllers cdlab_identifier_setup
                      GTest::gtest_main cdlab_options)
gtest_discover_tests(cdlab_config_tests)

# The shipped industrial-size scenarios (paper-machine-240, wide-1000) against their formula.
add_executable(cdlab_industrial_scenario_tests test_industrial_scenarios.cpp)
target_link_libraries(cdlab_industrial_scenario_tests PRIVATE cdlab_config GTest::gtest_main
                      cdlab_options)
gtest_discover_tests(cdlab_industrial_scenario_tests)

# docs/SCENARIO.md and docs/scenario.schema.json are generated from the key and controller
# settings declarations: these fail when the checked-in files differ from what
# cdlab-scenario-doc prints (or `cdlab schema` prints something else), and when a shipped
# scenario does not validate against `cdlab schema` (or a known-bad one, a bad controller
# setting among them, does). Debian's python3
# (3.11: tomllib) with python3-jsonschema (scripts/install-deps.sh).
find_program(CDLAB_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(CDLAB_SYSTEM_PYTHON)
  add_test(NAME config_scenario_reference
           COMMAND ${CDLAB_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/scenario_docs_test.py reference
                   $<TARGET_FILE:cdlab-scenario-doc> $<TARGET_FILE:cdlab> ${CMAKE_SOURCE_DIR}/docs/SCENARIO.md
                   ${CMAKE_SOURCE_DIR}/docs/scenario.schema.json)
  add_test(NAME config_scenario_schema
           COMMAND ${CDLAB_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/scenario_docs_test.py schema
                   $<TARGET_FILE:cdlab> ${CMAKE_SOURCE_DIR}/scenarios)
endif()
