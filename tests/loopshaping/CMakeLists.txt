# Loop-shaping controller: settings, design rule, closed loops on the paper's plants, no
# allocation in step() (tests/support's counter).
if(TARGET cdlab_loopshaping)
  add_executable(cdlab_loopshaping_tests
    test_settings.cpp
    test_design.cpp
    test_controller.cpp)
  target_link_libraries(cdlab_loopshaping_tests PRIVATE cdlab_loopshaping cdlab_core
                        cdlab_alloc_counter cdlab_test_support GTest::gtest_main cdlab_options)
  gtest_discover_tests(cdlab_loopshaping_tests TEST_PREFIX "loopshaping." DISCOVERY_TIMEOUT 60)
endif()
