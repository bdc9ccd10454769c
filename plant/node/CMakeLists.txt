# cdlab-plant: the thin DDS node around the plant library (docs/PROTOCOL.md).
add_executable(cdlab-plant main.cpp plant_node.cpp)
target_link_libraries(cdlab-plant PRIVATE cdlab_plant_setup cdlab_dds
                      CLI11::CLI11 cdlab_options)
install(TARGETS cdlab-plant RUNTIME DESTINATION bin)
