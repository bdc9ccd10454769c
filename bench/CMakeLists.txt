# Benchmarks (Google Benchmark), one folder per component; built with CDLAB_BUILD_BENCHMARKS.
file(GLOB cdlab_bench_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS cdlab_bench_dirs)
  get_filename_component(leaf ${dir} NAME)
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt AND NOT leaf IN_LIST CDLAB_SKIP)
    add_subdirectory(${dir})
  endif()
endforeach()
