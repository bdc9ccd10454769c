# System tests: the docker compose testbed and a multi-host run across network namespaces.
# Each script exits 77 (skipped) when the machine cannot run it (no Docker engine, not root);
# CI provides both (.ci/run installs and starts what they need).
foreach(t compose netns)
  add_test(NAME system_${t} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/${t}_test.sh
           ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/bin)
  set_tests_properties(system_${t} PROPERTIES LABELS system SKIP_RETURN_CODE 77 TIMEOUT 2400
                       RUN_SERIAL TRUE)
endforeach()
