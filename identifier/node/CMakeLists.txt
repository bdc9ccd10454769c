# cdlab-identifier: the DDS node that maps Control/Profile onto the bump-test runner and
# publishes the identified ProcessModel (docs/PROTOCOL.md). Plan and settings come from the
# identifier's scenario glue, as in the in-process experiment, so both compute the same model.
add_executable(cdlab-identifier identifier_node.cpp)
target_link_libraries(cdlab-identifier PRIVATE cdlab_identifier_setup cdlab_dds CLI11::CLI11
                      cdlab_options)
install(TARGETS cdlab-identifier RUNTIME DESTINATION bin)
