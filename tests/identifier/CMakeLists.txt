add_executable(cdlab_identifier_tests
  test_bump_plan.cpp
  test_runner.cpp
  test_fits.cpp
  test_statistics.cpp
  test_lifecycle.cpp)
target_link_libraries(cdlab_identifier_tests PRIVATE cdlab_identifier cdlab_core GTest::gtest_main
                      cdlab_options)
gtest_discover_tests(cdlab_identifier_tests TEST_PREFIX "identifier." DISCOVERY_TIMEOUT 60)
