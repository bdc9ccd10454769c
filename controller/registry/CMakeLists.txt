# The shipped controller kinds, by name: the only place besides each controller's own folder
# that names them.
add_library(cdlab_controllers STATIC src/builtin.cpp)
target_include_directories(cdlab_controllers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_controllers PUBLIC cdlab_core PRIVATE cdlab_svd cdlab_qpf
                      cdlab_loopshaping cdlab_options)
