# Scenario -> configured cores, arm metrics and the in-process experiment. No DDS: the nodes
# and the Monte Carlo build their cores from the same scenario and seed through this library.
add_library(cdlab_experiment STATIC src/setup.cpp src/metrics.cpp src/in_process.cpp)
target_include_directories(cdlab_experiment PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_experiment PUBLIC cdlab_config cdlab_plant cdlab_identifier cdlab_svd
                      cdlab_qpf PRIVATE cdlab_options)
