# The controller SDK from outside the tree: install cdlab into a temporary prefix, build
# examples/pi-controller against the installed package only, run a scenario with it as an arm
# and swap to it live (DDS domain 61, loopback).
add_test(NAME sdk_pi_example COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/pi_example_test.sh
         ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} 61)
set_tests_properties(sdk_pi_example PROPERTIES LABELS integration TIMEOUT 900)
