# Regression tests of the bugs the fuzz targets found (docs/FUZZING.md), where the fixed code
# has no unit test folder of its own (idl/src/convert.cpp). The corpus replays themselves are
# registered in fuzz/CMakeLists.txt.
add_executable(cdlab_fuzz_regression_tests test_convert.cpp)
target_link_libraries(cdlab_fuzz_regression_tests PRIVATE cdlab_dds GTest::gtest_main cdlab_options)
gtest_discover_tests(cdlab_fuzz_regression_tests TEST_PREFIX "fuzz." PROPERTIES LABELS unit
                     DISCOVERY_TIMEOUT 60)
