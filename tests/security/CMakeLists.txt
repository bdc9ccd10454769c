# DDS Security tests (docs/SECURITY.md): `cdlab run --security` against intruders, and a
# capture of lo. DDS domain ids 70-79.

add_executable(security_attacker attacker.cpp)
target_link_libraries(security_attacker PRIVATE cdlab_dds CLI11::CLI11 nlohmann_json::nlohmann_json
                      cdlab_options)

# cdlab_security_test(NAME DOMAIN MAIN SOURCES...): DOMAIN and DOMAIN + 1 are the test's.
function(cdlab_security_test name domain main)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE cdlab_process GTest::gtest ${main} SQLite::SQLite3
                        nlohmann_json::nlohmann_json cdlab_options)
  target_compile_definitions(${name} PRIVATE CDLAB_TEST_DOMAIN=${domain}
                             CDLAB_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                             CDLAB_TEST_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                             CDLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(${name} cdlab cdlab-plant cdlab-identifier cdlab-controller security_attacker)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 600 LABELS integration SKIP_RETURN_CODE 77)
endfunction()

cdlab_security_test(security_attacks 70 GTest::gtest_main attack_test.cpp)
cdlab_security_test(security_capture 72 "" capture_test.cpp)

add_executable(security_settings settings_test.cpp)
target_link_libraries(security_settings PRIVATE cdlab_security cdlab_dds GTest::gtest_main cdlab_options)
add_test(NAME security_settings COMMAND security_settings)
set_tests_properties(security_settings PROPERTIES TIMEOUT 60 LABELS unit)
