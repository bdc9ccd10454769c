# The orchestrator: child-process supervision (also used by the integration tests), the run
# record, reports and the `cdlab` executable. The run over DDS is split by responsibility
# (include/cdlab/orchestrator/dds_run.hpp lists the pieces); their headers are private (src/).
add_library(cdlab_process STATIC src/child_process.cpp)
target_include_directories(cdlab_process PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_process PRIVATE cdlab_options)

add_library(cdlab_orchestrator STATIC
  src/text_format.cpp
  src/run_record.cpp
  src/run_record_reader.cpp src/report_command.cpp
  src/report.cpp
  src/report_summary.cpp
  src/report_spectrum.cpp
  src/report_maps.cpp
  src/report_diagnosis.cpp
  src/spectrum.cpp
  src/components.cpp
  src/control_channel.cpp
  src/reader_census.cpp
  src/sample_joiner.cpp
  src/display_relay.cpp
  src/design_collector.cpp
  src/run_loop.cpp
  src/swap_coordinator.cpp
  src/phase_runner.cpp
  src/dds_run.cpp
  src/remote.cpp
  src/security_init.cpp
  src/sweep_figure.cpp)
target_include_directories(cdlab_orchestrator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_orchestrator PUBLIC cdlab_experiment cdlab_dds cdlab_process
                      nlohmann_json::nlohmann_json SQLite::SQLite3 Threads::Threads
                      PRIVATE cdlab_options)

# `cdlab dashboard` (issue 17): the DDS feed of the dashboard's model and its HTTP server
# (Debian's cpp-httplib). A library of its own, so only cdlab links the HTTP server.
add_library(cdlab_dashboard_server STATIC src/dashboard_feed.cpp src/dashboard_server.cpp)
target_include_directories(cdlab_dashboard_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_dashboard_server PUBLIC cdlab_orchestrator cdlab_dashboard
                      PRIVATE PkgConfig::HTTPLIB Threads::Threads cdlab_options)

add_executable(cdlab src/main.cpp)
target_link_libraries(cdlab PRIVATE cdlab_orchestrator cdlab_dashboard_server CLI11::CLI11
                      cdlab_options)

install(TARGETS cdlab RUNTIME DESTINATION bin)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/scenarios/ DESTINATION share/cdlab/scenarios
        FILES_MATCHING PATTERN "*.toml")
