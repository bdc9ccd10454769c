# Unit tests of cdlab_core: known answers from the paper and closed forms.
add_executable(cdlab_core_tests
  test_structure.cpp
  test_pseudo_svd.cpp
  test_constraints.cpp
  test_disturbance.cpp
  test_statistics_fopdt.cpp
  test_process_model.cpp
  test_modal_basis.cpp
  test_ownership_timeline.cpp
  test_text_format.cpp)
target_link_libraries(cdlab_core_tests PRIVATE cdlab_core cdlab_alloc_counter GTest::gtest_main Threads::Threads
                                               cdlab_options)
gtest_discover_tests(cdlab_core_tests TEST_PREFIX "core." DISCOVERY_TIMEOUT 60)
