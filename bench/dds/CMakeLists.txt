add_executable(bench_dds_roundtrip bench_roundtrip.cpp closed_loop.cpp)
# cdlab_run: the closed-loop benchmark starts its components with the orchestrator's
# launch_plan and drives them through the same phases.
target_link_libraries(bench_dds_roundtrip PRIVATE cdlab_run cdlab_dds cdlab_core
                      cdlab_plant_setup cdlab_identifier_setup cdlab_controllers cdlab_config
                      cdlab_process benchmark::benchmark SQLite::SQLite3 cdlab_options)
add_dependencies(bench_dds_roundtrip cdlab cdlab-plant cdlab-identifier cdlab-controller)
# bench/common/loop_harness.hpp: the loop of processes every such benchmark brings up.
target_include_directories(bench_dds_roundtrip PRIVATE ${PROJECT_SOURCE_DIR}/bench/common)
# The per-process timeline of one lockstep sample (the nodes run with --timeline).
add_executable(bench_timeline bench_timeline.cpp)
target_include_directories(bench_timeline PRIVATE ${PROJECT_SOURCE_DIR}/bench/common)
target_link_libraries(bench_timeline PRIVATE cdlab_run cdlab_dds cdlab_core cdlab_process
                      CLI11::CLI11 cdlab_options)
add_dependencies(bench_timeline cdlab-plant cdlab-identifier cdlab-controller)
