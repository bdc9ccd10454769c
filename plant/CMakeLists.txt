# Pure plant library (docs/DESIGN.md §3): continuous-time CD process integrated with SUNDIALS CVODE,
# transport delay, noise, disturbance and actuator limit enforcement. No DDS include here; the
# DDS node (cdlab-plant) lives in node/ and only maps topics to this library.
add_library(cdlab_plant STATIC
  src/cd_process.cpp
  src/cvode_integrator.cpp
  src/delay_line.cpp
  src/actuator_limiter.cpp
  src/bending_projection.cpp
  src/exact_discrete_plant.cpp
  src/structured_gain.cpp
  src/modal_propagator.cpp
  src/plant_simulator.cpp
  src/plant_lifecycle.cpp
  src/command_guard.cpp)
target_include_directories(cdlab_plant PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_plant
  PUBLIC cdlab_core Eigen3::Eigen
  PRIVATE SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunnonlinsolfixedpoint_shared cdlab_options)
set_target_properties(cdlab_plant PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Scenario -> plant settings, disturbance and seeds: shared by the node and the in-process
# experiment so both compute the same numbers.
add_library(cdlab_plant_setup STATIC setup/src/scenario_setup.cpp)
target_include_directories(cdlab_plant_setup PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/setup/include)
target_link_libraries(cdlab_plant_setup PUBLIC cdlab_plant cdlab_config PRIVATE cdlab_options)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node/CMakeLists.txt)
  add_subdirectory(node)
endif()
