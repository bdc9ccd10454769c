# The orchestrator, one library per job (docs/DESIGN.md §1 "Layout"); each folder has its
# public headers in include/cdlab/<job>/ and its sources (and private headers) in src/.
#   process/   cdlab_process    child processes (also used by the integration tests and benches)
#   record/    cdlab_record     the SQLite run record and the JSON of models and designs; no DDS
#   report/    cdlab_report     summary.json, report.md, figures, spectra, maps, sweep figure; no DDS
#   run/       cdlab_run        the live run over DDS (phases, Control, samples, swaps, pause, ...)
#   remote/    cdlab_remote     swap, pause, resume and status clients of a running run
#   security/  cdlab_security   `cdlab security init`
#   cli/       cdlab            the executable: one file per subcommand, main.cpp dispatches
foreach(job process record report run remote security cli)
  add_subdirectory(${job})
endforeach()

install(DIRECTORY ${CMAKE_SOURCE_DIR}/scenarios/ DESTINATION share/cdlab/scenarios
        FILES_MATCHING PATTERN "*.toml")
