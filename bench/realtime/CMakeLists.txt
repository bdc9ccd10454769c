# Real-time jitter and per-process memory of the closed loop of real processes over
# DDS. Plain programs (CLI11 flags) that print every figure in one run; see bench/README.md.
foreach(bench bench_realtime bench_memory)
  add_executable(${bench} ${bench}.cpp)
  # bench/common/loop_harness.hpp: the loop of processes every such benchmark brings up.
  target_include_directories(${bench} PRIVATE ${PROJECT_SOURCE_DIR}/bench/common)
  # cdlab_run: the components start from the orchestrator's launch_plan.
  target_link_libraries(${bench} PRIVATE cdlab_run cdlab_dds cdlab_core cdlab_process
                        CLI11::CLI11 cdlab_options)
  add_dependencies(${bench} cdlab-plant cdlab-identifier cdlab-controller)
endforeach()
