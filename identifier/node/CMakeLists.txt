# cdlab-identifier: the DDS node that maps Control/Profile onto the bump-test runner and
# publishes the identified ProcessModel (docs/PROTOCOL.md). The cores come from
# cdlab_experiment, so the node computes exactly what the in-process path computes.
add_executable(cdlab-identifier identifier_node.cpp)
target_link_libraries(cdlab-identifier PRIVATE cdlab_experiment cdlab_dds CLI11::CLI11
                      nlohmann_json::nlohmann_json cdlab_options)
