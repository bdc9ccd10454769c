# End-to-end test of the dashboard in a real browser: `cdlab run --dashboard`, Debian's
# chromium headless driven over the DevTools protocol on loopback (domain 226). Skipped (77)
# without chromium. Its artifact: build/tests/e2e/dashboard/dashboard.png.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME e2e_dashboard_chromium
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dashboard_chromium.py
                   ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/dashboard 226)
  set_tests_properties(e2e_dashboard_chromium PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77
                       LABELS "e2e;integration")
endif()
