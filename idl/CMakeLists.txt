# Topic types (cdlab.idl) and the typed DDS layer (RAII handles, QoS in one place).
idlc_generate(TARGET cdlab_msg_generated FILES cdlab.idl DEFAULT_EXTENSIBILITY final)

# The generated C is compiled once, into this static library; everything else links it.
add_library(cdlab_msg STATIC)
target_link_libraries(cdlab_msg PRIVATE cdlab_msg_generated PUBLIC CycloneDDS::ddsc)
target_include_directories(cdlab_msg PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
set_target_properties(cdlab_msg PROPERTIES POSITION_INDEPENDENT_CODE ON LINKER_LANGUAGE C)

add_library(cdlab_dds STATIC
  src/error.cpp
  src/qos.cpp
  src/participant.cpp
  src/waitset.cpp
  src/convert.cpp
  src/component.cpp
  src/signals.cpp
  src/command_writer.cpp
  src/liveliness_watch.cpp
  src/discovery.cpp)
target_include_directories(cdlab_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_dds PUBLIC cdlab_msg cdlab_core CLI11::CLI11 Eigen3::Eigen CycloneDDS::ddsc PRIVATE cdlab_options)
