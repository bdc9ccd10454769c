# Unit tests of the orchestrator's report writer: the spatial spectrum against closed forms,
# summary.json and report.md of in-process results (no DDS).
add_executable(cdlab_orchestrator_tests test_spectrum.cpp test_report.cpp test_run_record_reader.cpp)
target_link_libraries(cdlab_orchestrator_tests PRIVATE cdlab_report cdlab_record GTest::gtest_main
                                                       cdlab_options)
gtest_discover_tests(cdlab_orchestrator_tests TEST_PREFIX "orchestrator." DISCOVERY_TIMEOUT 60)

# The per-direction diagnosis in the run folder (report_diagnosis.cpp).
add_executable(cdlab_report_diagnosis_tests test_report_diagnosis.cpp)
target_link_libraries(cdlab_report_diagnosis_tests PRIVATE cdlab_report GTest::gtest_main
                                                           cdlab_options)
gtest_discover_tests(cdlab_report_diagnosis_tests TEST_PREFIX "orchestrator." DISCOVERY_TIMEOUT 60)

# The display relay over loopback DDS (domain 222): decimation with the time passed in, and the
# RESET for late joiners.
add_executable(cdlab_display_relay_tests test_display_relay.cpp)
target_link_libraries(cdlab_display_relay_tests PRIVATE cdlab_run GTest::gtest_main
                                                        cdlab_options)
target_include_directories(cdlab_display_relay_tests PRIVATE ${CMAKE_SOURCE_DIR}/orchestrator/run/src)
target_compile_definitions(cdlab_display_relay_tests PRIVATE CDLAB_TEST_DOMAIN=222)
gtest_discover_tests(cdlab_display_relay_tests TEST_PREFIX "orchestrator." DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS unit)

# Who else reads the run, over loopback DDS (domain 221): the partition rule, foreign and own
# readers, and the DDS layer's discovery calls beneath.
add_executable(cdlab_reader_census_tests test_reader_census.cpp)
target_link_libraries(cdlab_reader_census_tests PRIVATE cdlab_run GTest::gtest_main cdlab_options)
target_include_directories(cdlab_reader_census_tests PRIVATE ${CMAKE_SOURCE_DIR}/orchestrator/run/src)
target_compile_definitions(cdlab_reader_census_tests PRIVATE CDLAB_TEST_DOMAIN=221)
gtest_discover_tests(cdlab_reader_census_tests TEST_PREFIX "orchestrator." DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS unit)

# The live run's decisions without DDS (cdlab_run_logic): the control channel's bookkeeping, the
# sample joiner's, the swap coordinator's and the phase runner's watch over an arm, with the
# time and the arm's state passed in.
add_executable(cdlab_run_logic_tests test_control_book.cpp test_sample_join.cpp test_swap_rules.cpp
                                     test_arm_watch.cpp)
target_link_libraries(cdlab_run_logic_tests PRIVATE cdlab_run_logic GTest::gtest_main cdlab_options)
target_compile_definitions(cdlab_run_logic_tests PRIVATE CDLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(cdlab_run_logic_tests TEST_PREFIX "orchestrator." DISCOVERY_TIMEOUT 60)
