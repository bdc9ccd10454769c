# The `cdlab` executable: one file per subcommand (subcommand.hpp lists them); main.cpp only
# dispatches. The only place that defines subcommands (tests/architecture checks it).
add_executable(cdlab
  main.cpp
  timeout_option.cpp
  study.cpp
  run.cpp
  montecarlo.cpp
  sweep.cpp
  merge.cpp
  report.cpp
  swap.cpp
  pause_resume.cpp
  status.cpp
  dashboard.cpp
  scenarios.cpp
  check.cpp
  schema.cpp
  security.cpp)
target_link_libraries(cdlab PRIVATE cdlab_run cdlab_report cdlab_remote cdlab_process
                      cdlab_security cdlab_record cdlab_dashboard_server cdlab_experiment cdlab_controllers
                      cdlab_config CLI11::CLI11
                      cdlab_options)

install(TARGETS cdlab RUNTIME DESTINATION bin)
