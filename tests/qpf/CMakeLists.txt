add_executable(test_qpf test_qpf.cpp test_qpf_settings.cpp)
target_link_libraries(test_qpf PRIVATE cdlab_qpf cdlab_core cdlab_test_support GTest::gtest_main
                      cdlab_options)
gtest_discover_tests(test_qpf TEST_PREFIX "qpf." DISCOVERY_TIMEOUT 60)

# Separate binary: it replaces the global allocation functions to count allocations.
add_executable(test_qpf_alloc test_qpf_alloc.cpp)
target_link_libraries(test_qpf_alloc PRIVATE cdlab_qpf cdlab_core cdlab_alloc_counter cdlab_test_support
                      GTest::gtest_main cdlab_options)
gtest_discover_tests(test_qpf_alloc TEST_PREFIX "qpf." DISCOVERY_TIMEOUT 60)
