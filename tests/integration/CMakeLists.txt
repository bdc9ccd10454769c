# Integration tests: real executables over DDS on loopback. Every test gets its own DDS
# domain id (CDLAB_TEST_DOMAIN) so ctest can run them in parallel.

add_executable(skeleton_plant skeleton_plant.cpp)
target_link_libraries(skeleton_plant PRIVATE cdlab_dds CLI11::CLI11 cdlab_options)
add_executable(skeleton_controller skeleton_controller.cpp)
target_link_libraries(skeleton_controller PRIVATE cdlab_dds CLI11::CLI11 cdlab_options)

# cdlab_integration_test(NAME DOMAIN SOURCES...)
function(cdlab_integration_test name domain)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE cdlab_process GTest::gtest_main cdlab_options)
  target_compile_definitions(${name} PRIVATE CDLAB_TEST_DOMAIN=${domain}
                             CDLAB_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                             CDLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 300 LABELS integration)
endfunction()

cdlab_integration_test(integration_skeleton 10 skeleton_test.cpp)
add_dependencies(integration_skeleton skeleton_plant skeleton_controller)

# ---- cdlab-plant node tests (domain ids 20-29): the real executable driven over DDS, the test
# acting as orchestrator and controller. The reference plant is set up through the plant's
# scenario glue (cdlab_plant_setup), as the node sets it up.
cdlab_integration_test(integration_plant_faults 20 plant_faults_test.cpp)
cdlab_integration_test(integration_plant_ownership 21 plant_ownership_test.cpp)
cdlab_integration_test(integration_plant_determinism 22 plant_determinism_test.cpp)
cdlab_integration_test(integration_plant_control 23 plant_control_test.cpp)
cdlab_integration_test(integration_plant_lifecycle 24 plant_lifecycle_test.cpp)
# A RESET the plant refuses leaves it in its run (domain 230).
cdlab_integration_test(integration_plant_refused_reset 230 plant_refused_reset_test.cpp)
foreach(t faults ownership determinism control lifecycle refused_reset)
  target_link_libraries(integration_plant_${t} PRIVATE cdlab_dds cdlab_plant_setup cdlab_config)
  add_dependencies(integration_plant_${t} cdlab-plant)
endforeach()

# ---- how a scenario travels (domain 25 for the plant node; its `cdlab run` uses domain 58):
# matrix files resolved by the orchestrator and sent inline, names safe in gnuplot scripts.
cdlab_integration_test(integration_scenario_transport 25 scenario_transport_test.cpp)
target_link_libraries(integration_scenario_transport PRIVATE cdlab_dds cdlab_plant_setup
                      cdlab_config cdlab_report SQLite::SQLite3
                      nlohmann_json::nlohmann_json)
add_dependencies(integration_scenario_transport cdlab cdlab-plant cdlab-identifier
                 cdlab-controller)

# ---- identifier and controller nodes (domain ids 30-49): the test plays the orchestrator and,
# in some tests, the plant; run_in_process (cdlab_experiment) gives the reference numbers.
cdlab_integration_test(integration_identifier 30 identifier_test.cpp)
cdlab_integration_test(integration_controller 31 controller_test.cpp)
foreach(t identifier controller)
  target_link_libraries(integration_${t} PRIVATE cdlab_dds cdlab_experiment cdlab_plant_setup
                        cdlab_identifier_setup cdlab_config)
  add_dependencies(integration_${t} cdlab-plant cdlab-identifier cdlab-controller)
endforeach()

# ---- --timeline of cdlab-plant and cdlab-controller (bench_timeline's recorder), domain 211
cdlab_integration_test(integration_timeline 211 timeline_test.cpp)
target_link_libraries(integration_timeline PRIVATE cdlab_dds cdlab_plant_setup cdlab_config)
add_dependencies(integration_timeline cdlab-plant cdlab-identifier cdlab-controller)

# ---- orchestrator (domain ids 50-59)
cdlab_integration_test(integration_orchestrator 50 orchestrator_test.cpp)
target_link_libraries(integration_orchestrator PRIVATE cdlab_experiment cdlab_dds SQLite::SQLite3
                      nlohmann_json::nlohmann_json)
add_dependencies(integration_orchestrator cdlab cdlab-plant cdlab-identifier cdlab-controller)
set_tests_properties(integration_orchestrator PROPERTIES TIMEOUT 900)

# ---- two `cdlab run --attach` in a row with components started by hand (domain 229: the
# ids past 230 that were free are no valid --domain of cdlab and its components)
cdlab_integration_test(integration_attached_runs 229 attached_runs_test.cpp)
target_link_libraries(integration_attached_runs PRIVATE cdlab_dds cdlab_config SQLite::SQLite3
                      nlohmann_json::nlohmann_json)
add_dependencies(integration_attached_runs cdlab cdlab-plant cdlab-identifier cdlab-controller)

# ---- the components' exit after kill -9 of `cdlab run` (domain 228, the trials one after
# another)
cdlab_integration_test(integration_orphan_exit 228 orphan_exit_test.cpp)
target_link_libraries(integration_orphan_exit PRIVATE cdlab_dds SQLite::SQLite3
                      nlohmann_json::nlohmann_json)
add_dependencies(integration_orphan_exit cdlab cdlab-plant cdlab-identifier cdlab-controller)

# ---- command guard and hot-standby failover (domain ids 90-99)
cdlab_integration_test(integration_command_guard 90 command_guard_test.cpp)
target_link_libraries(integration_command_guard PRIVATE cdlab_dds SQLite::SQLite3
                      nlohmann_json::nlohmann_json)
add_dependencies(integration_command_guard cdlab cdlab-plant cdlab-identifier cdlab-controller)
cdlab_integration_test(integration_failover 91 failover_test.cpp)
target_link_libraries(integration_failover PRIVATE cdlab_dds cdlab_experiment cdlab_plant_setup
                      cdlab_config SQLite::SQLite3 nlohmann_json::nlohmann_json)
add_dependencies(integration_failover cdlab cdlab-plant cdlab-identifier cdlab-controller)

# ---- the run record (domain ids 62-64): RunRecord alone, and `cdlab run` with a reader
# polling run.sqlite and a kill -9 of the orchestrator.
cdlab_integration_test(integration_run_record 62 run_record_test.cpp)
target_link_libraries(integration_run_record PRIVATE cdlab_record SQLite::SQLite3)
add_dependencies(integration_run_record cdlab cdlab-plant cdlab-identifier cdlab-controller)

# ---- a run whose loop never closed (domain ids 180-185): a stranger owns every command
cdlab_integration_test(integration_open_loop 180 open_loop_test.cpp)
target_link_libraries(integration_open_loop PRIVATE cdlab_dds SQLite::SQLite3
                      nlohmann_json::nlohmann_json)
add_dependencies(integration_open_loop cdlab cdlab-plant cdlab-identifier cdlab-controller)

# ---- `cdlab report` (domain ids 214-215): the run folder written again from run.sqlite alone
# equals the one `cdlab run` wrote, byte for byte.
cdlab_integration_test(integration_report 214 report_test.cpp)
target_link_libraries(integration_report PRIVATE SQLite::SQLite3)
add_dependencies(integration_report cdlab cdlab-plant cdlab-identifier cdlab-controller)

# ---- supervision (domain ids 80-89): deaths, a killed orchestrator, a failing integrator,
# collisions of runs
cdlab_integration_test(integration_supervision 80 supervision_test.cpp)
target_link_libraries(integration_supervision PRIVATE cdlab_dds SQLite::SQLite3)
add_dependencies(integration_supervision cdlab cdlab-plant cdlab-identifier cdlab-controller)

# ---- a controller stalled across a RESET (SIGSTOP past the participant lease) answers it
# when it is back and the run completes (domain 216)
cdlab_integration_test(integration_stall 216 stall_test.cpp)
target_link_libraries(integration_stall PRIVATE cdlab_dds SQLite::SQLite3 nlohmann_json::nlohmann_json)
add_dependencies(integration_stall cdlab cdlab-plant cdlab-identifier cdlab-controller)

# ---- oracle arms (domain ids 191-195): controllers design for the true model on an oracle
# arm's RESET; `cdlab run` equals run_in_process bit for bit.
cdlab_integration_test(integration_oracle 191 oracle_test.cpp)
target_link_libraries(integration_oracle PRIVATE cdlab_experiment cdlab_config SQLite::SQLite3
                      nlohmann_json::nlohmann_json)
add_dependencies(integration_oracle cdlab cdlab-plant cdlab-identifier cdlab-controller)

# ---- studies (no DDS: sweep, montecarlo --shard and merge run in-process; the domain argument
# is unused): the real cdlab executable, merged shards equal the unsharded JSON byte for byte.
cdlab_integration_test(integration_studies_cli 0 studies_cli_test.cpp)
add_dependencies(integration_studies_cli cdlab)

# ---- `cdlab dashboard` beside a run (domain ids 224-225): the page's data, its event stream,
# bad and good swap requests over HTTP (Debian's cpp-httplib as the client).
cdlab_integration_test(integration_dashboard 224 dashboard_test.cpp)
target_link_libraries(integration_dashboard PRIVATE PkgConfig::HTTPLIB SQLite::SQLite3
                      nlohmann_json::nlohmann_json)
add_dependencies(integration_dashboard cdlab cdlab-plant cdlab-identifier cdlab-controller
                 cdlab_dashboard_web)
set_tests_properties(integration_dashboard PROPERTIES TIMEOUT 600)
# The installed tree (cmake --install into a fresh prefix; domain 223): the page is found beside
# the installed executable.
add_test(NAME integration_dashboard_installed
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/dashboard_installed_test.sh ${CMAKE_BINARY_DIR} 223)
set_tests_properties(integration_dashboard_installed PROPERTIES TIMEOUT 300 LABELS integration)
