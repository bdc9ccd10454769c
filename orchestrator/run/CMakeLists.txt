# The live run's decisions apart from DDS (logic/): plain classes with time and samples passed
# in, unit-tested without a domain (tests/orchestrator); the DDS code in src/ converts and
# forwards. The architecture test checks that this target links no DDS.
add_library(cdlab_run_logic STATIC logic/src/control_book.cpp logic/src/sample_join.cpp
            logic/src/swap_rules.cpp logic/src/arm_watch.cpp)
target_include_directories(cdlab_run_logic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/logic/include)
target_link_libraries(cdlab_run_logic PUBLIC cdlab_core cdlab_config PRIVATE cdlab_options)

# `cdlab run` over DDS: the components of a run and the live run split by responsibility
# (include/cdlab/run/dds_run.hpp lists the pieces; their headers are private, src/).
add_library(cdlab_run STATIC
  src/run_options.cpp
  src/components.cpp
  src/control_channel.cpp
  src/reader_census.cpp
  src/sample_joiner.cpp
  src/display_relay.cpp
  src/design_collector.cpp
  src/run_loop.cpp
  src/swap_coordinator.cpp
  src/phase_runner.cpp
  src/dds_run.cpp)
target_include_directories(cdlab_run PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_run PUBLIC cdlab_run_logic cdlab_experiment cdlab_dds
                      PRIVATE cdlab_record cdlab_process Threads::Threads cdlab_options)
