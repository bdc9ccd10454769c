# The in-process experiment: arm metrics, the whole experiment of a scenario in one process
# and the Monte Carlo over seeds. No DDS: it builds its cores through the same scenario glue
# as the nodes (plant/setup, identifier/setup, config::build_controller), so both paths
# compute the same numbers bit for bit.
add_library(cdlab_experiment STATIC src/metrics.cpp src/in_process.cpp src/montecarlo.cpp
            src/diagnosis.cpp src/sweep.cpp src/merge.cpp src/verdict.cpp)
target_include_directories(cdlab_experiment PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_experiment PUBLIC cdlab_config cdlab_plant_setup cdlab_identifier_setup
                      cdlab_controllers nlohmann_json::nlohmann_json Threads::Threads
                      PRIVATE cdlab_options
                      # sweep.cpp writes --set values into the scenario's TOML
                      tomlplusplus::tomlplusplus
                      # the diagnosis reads the designs of the built-in cores (diagnosis.hpp)
                      cdlab_svd cdlab_qpf cdlab_loopshaping)
