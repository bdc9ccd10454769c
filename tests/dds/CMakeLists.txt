# Unit tests of the typed DDS layer's own code that needs no DDS traffic (idl/include/cdlab/dds):
# the --timeline recorder of the nodes. Linked with the allocation counter (which replaces the
# global allocation functions), so these tests have a binary of their own.
add_executable(cdlab_dds_tests test_sample_timeline.cpp)
target_link_libraries(cdlab_dds_tests PRIVATE cdlab_dds cdlab_alloc_counter GTest::gtest_main
                      cdlab_options)
target_include_directories(cdlab_dds_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)
gtest_discover_tests(cdlab_dds_tests TEST_PREFIX "dds." PROPERTIES LABELS unit)
