# The controller nodes: one generic node source around a core::ControllerCore, built twice.
# cdlab-svd and cdlab-qpf differ only in the core they build and their defaults (id and
# ownership strength, docs/PROTOCOL.md: svd 20, qpf 10).
foreach(kind svd qpf)
  add_executable(cdlab-${kind} controller_node.cpp)
  target_link_libraries(cdlab-${kind} PRIVATE cdlab_experiment cdlab_dds CLI11::CLI11
                        nlohmann_json::nlohmann_json cdlab_options)
endforeach()
target_compile_definitions(cdlab-svd PRIVATE CDLAB_CONTROLLER_KIND="svd" CDLAB_DEFAULT_STRENGTH=20)
target_compile_definitions(cdlab-qpf PRIVATE CDLAB_CONTROLLER_KIND="qpf" CDLAB_DEFAULT_STRENGTH=10)
