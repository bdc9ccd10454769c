add_executable(test_svd
  test_mu.cpp
  test_imc_pid.cpp
  test_design.cpp
  test_controller.cpp
  alloc_counter.cpp)
target_link_libraries(test_svd PRIVATE cdlab_svd cdlab_core GTest::gtest_main cdlab_options)
gtest_discover_tests(test_svd TEST_PREFIX "svd." DISCOVERY_TIMEOUT 60)
