# Controllers (docs/DESIGN.md §5, §6): one pure library per kind, the registry of the shipped
# kinds, the SDK (the plug-in interface's DDS node) and the generic node that serves every
# registered kind.
add_subdirectory(svd)
add_subdirectory(qpf)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/loopshaping/CMakeLists.txt)
  add_subdirectory(loopshaping)
endif()
add_subdirectory(registry)
add_subdirectory(sdk)
add_subdirectory(node)
