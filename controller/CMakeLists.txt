# Controllers (DESIGN §5, §6): pure libraries first, then the DDS node that serves them.
add_subdirectory(svd)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/qpf/CMakeLists.txt)
  add_subdirectory(qpf)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node/CMakeLists.txt)
  add_subdirectory(node)
endif()
