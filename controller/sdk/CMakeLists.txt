# The controller SDK: the plug-in interface (core/controller.hpp) and the DDS node that drives
# any ControllerCore. Installed with a CMake package (find_package(cdlab), target
# cdlab::controller_sdk) so a user's controller builds outside this tree.
add_library(cdlab_controller_sdk STATIC src/controller_node.cpp)
target_include_directories(cdlab_controller_sdk PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(cdlab_controller_sdk PUBLIC cdlab_core PRIVATE cdlab_dds cdlab_config
                      CLI11::CLI11 cdlab_options)
