# Plant library tests (docs/DESIGN.md §3): closed-form step responses, delay, noise statistics,
# determinism, limit enforcement, disturbance, the node's lifecycle and command guard; and a separate binary that counts heap
# allocations in the per-sample path (it replaces the global allocation functions, so it must
# not share a binary with other tests).
add_executable(cdlab_plant_tests
  test_step_response.cpp
  test_noise_disturbance.cpp
  test_limiter.cpp
  test_components.cpp
  test_structured_gain.cpp
  test_plant_lifecycle.cpp
  test_command_guard.cpp)
target_link_libraries(cdlab_plant_tests PRIVATE cdlab_plant cdlab_core GTest::gtest_main cdlab_options)
gtest_discover_tests(cdlab_plant_tests TEST_PREFIX "plant.")

add_executable(cdlab_plant_alloc_tests test_allocation.cpp)
target_link_libraries(cdlab_plant_alloc_tests PRIVATE cdlab_plant cdlab_core cdlab_alloc_counter GTest::gtest cdlab_options)
gtest_discover_tests(cdlab_plant_alloc_tests TEST_PREFIX "plant.")
