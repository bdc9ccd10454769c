# `cmake --install`: the executables, the shipped scenarios, and the controller SDK as a
# versioned CMake package, so a controller written outside this tree builds with
#   find_package(cdlab 0.2 REQUIRED)
#   target_link_libraries(my_controller PRIVATE cdlab::controller_sdk)
# (examples/pi-controller). The SDK is one shared library holding the SDK node, the DDS layer,
# the scenario parser and the core numerics; its public headers are the core's and the SDK's.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# The core's objects are part of the library whole: a user's controller may call any core
# function (pseudo-SVD, structures, settings), not only those the SDK node uses.
add_library(cdlab_controller_sdk_shared SHARED ${CMAKE_SOURCE_DIR}/controller/sdk/src/controller_node.cpp
            $<TARGET_OBJECTS:cdlab_core>)
set_target_properties(cdlab_controller_sdk_shared PROPERTIES
  OUTPUT_NAME cdlab_controller_sdk VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME controller_sdk LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
target_include_directories(cdlab_controller_sdk_shared PUBLIC
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/controller/sdk/include>
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/core/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(cdlab_controller_sdk_shared
  PUBLIC Eigen3::Eigen
  PRIVATE cdlab_dds cdlab_config CLI11::CLI11 PkgConfig::FFTW3 cdlab_options)

install(TARGETS cdlab_controller_sdk_shared EXPORT cdlabTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/core/include/cdlab/core
                  ${CMAKE_SOURCE_DIR}/controller/sdk/include/cdlab/sdk
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/cdlab FILES_MATCHING PATTERN "*.hpp")
install(EXPORT cdlabTargets NAMESPACE cdlab:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cdlab)
configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/cdlabConfig.cmake.in
  ${CMAKE_BINARY_DIR}/cdlabConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cdlab)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/cdlabConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/cdlabConfig.cmake ${CMAKE_BINARY_DIR}/cdlabConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cdlab)
