add_executable(cdlab_experiment_tests test_montecarlo.cpp test_metrics.cpp test_oracle.cpp
               test_verdict.cpp)
target_link_libraries(cdlab_experiment_tests PRIVATE cdlab_experiment cdlab_alloc_counter
                      GTest::gtest_main cdlab_options)
gtest_discover_tests(cdlab_experiment_tests TEST_PREFIX "experiment." DISCOVERY_TIMEOUT 60)

# Per-direction closed-loop diagnosis (reads the built-in cores' designs, so it links them).
add_executable(cdlab_diagnosis_tests test_diagnosis.cpp)
target_link_libraries(cdlab_diagnosis_tests PRIVATE cdlab_experiment cdlab_svd cdlab_qpf
                      cdlab_loopshaping GTest::gtest_main cdlab_options)
gtest_discover_tests(cdlab_diagnosis_tests TEST_PREFIX "experiment." DISCOVERY_TIMEOUT 60)

# Studies: --set of the sweep, shards and their merge (docs/STUDIES.md).
add_executable(cdlab_studies_tests test_studies.cpp)
target_link_libraries(cdlab_studies_tests PRIVATE cdlab_experiment GTest::gtest_main cdlab_options)
gtest_discover_tests(cdlab_studies_tests TEST_PREFIX "experiment." DISCOVERY_TIMEOUT 60)

# paper-machine-240 in process: identification and a short SVD arm.
add_executable(cdlab_industrial_tests test_industrial.cpp)
target_link_libraries(cdlab_industrial_tests PRIVATE cdlab_experiment GTest::gtest_main
                      cdlab_options)
gtest_discover_tests(cdlab_industrial_tests TEST_PREFIX "experiment." DISCOVERY_TIMEOUT 60)
