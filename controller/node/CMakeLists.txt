# cdlab-controller: one generic node for every shipped controller kind (docs/PROTOCOL.md).
add_executable(cdlab-controller main.cpp)
target_link_libraries(cdlab-controller PRIVATE cdlab_controller_sdk cdlab_controllers cdlab_options)
install(TARGETS cdlab-controller RUNTIME DESTINATION bin)
