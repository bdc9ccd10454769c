# Unit tests live in one folder per library (tests/<component>/), integration and system
# tests in tests/integration and tests/system. Each folder is added when it exists so
# components can be developed independently.
include(GoogleTest)
file(GLOB cdlab_test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS cdlab_test_dirs)
  get_filename_component(leaf ${dir} NAME)
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt AND NOT leaf IN_LIST CDLAB_SKIP)
    add_subdirectory(${dir})
  endif()
endforeach()
