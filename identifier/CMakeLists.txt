# Identifier (docs/DESIGN.md §4): bump-test plans and runner, least squares, confidence intervals,
# dynamics fit. Pure library; the DDS node (node/) maps topics onto it.
add_library(cdlab_identifier STATIC
  src/bump_plan.cpp
  src/bump_test_runner.cpp
  src/least_squares.cpp
  src/dynamics_fit.cpp
  src/identify.cpp
  src/identifier_lifecycle.cpp)
target_include_directories(cdlab_identifier PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_identifier PUBLIC cdlab_core Eigen3::Eigen PRIVATE cdlab_options)
set_target_properties(cdlab_identifier PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Scenario -> bump plan, identifier settings, given model: shared by the node and the
# in-process experiment.
add_library(cdlab_identifier_setup STATIC setup/src/scenario_setup.cpp)
target_include_directories(cdlab_identifier_setup PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/setup/include)
target_link_libraries(cdlab_identifier_setup PUBLIC cdlab_identifier cdlab_config PRIVATE cdlab_options)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node/CMakeLists.txt)
  add_subdirectory(node)
endif()
