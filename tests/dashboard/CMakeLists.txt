# Unit tests of the dashboard's pure part: decimation, bounds, the JSON the page reads, sigma
# computed independently, the checks of the page's requests (no DDS, no HTTP).
add_executable(cdlab_dashboard_tests test_series.cpp test_live_model.cpp test_requests.cpp)
target_link_libraries(cdlab_dashboard_tests PRIVATE cdlab_dashboard GTest::gtest_main
                                                    cdlab_options)
gtest_discover_tests(cdlab_dashboard_tests TEST_PREFIX "dashboard." DISCOVERY_TIMEOUT 60)
