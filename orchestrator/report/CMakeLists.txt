# The run folder (summary.json, report.md, figures, spectra, maps, diagnosis) and the sweep
# figure, from an experiment's result. No DDS: the same writer serves `cdlab run` and the
# in-process studies; gnuplot runs as a child process.
add_library(cdlab_report STATIC
  src/report.cpp
  src/report_summary.cpp
  src/report_spectrum.cpp
  src/report_maps.cpp
  src/report_diagnosis.cpp
  src/spectrum.cpp
  src/gnuplot.cpp
  src/sweep_figure.cpp)
target_include_directories(cdlab_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_report PUBLIC cdlab_experiment nlohmann_json::nlohmann_json
                      PRIVATE cdlab_record cdlab_process cdlab_options)
