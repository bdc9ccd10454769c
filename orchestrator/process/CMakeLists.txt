# Child processes started from an argument vector and supervised (process groups, reaping).
add_library(cdlab_process STATIC src/child_process.cpp)
target_include_directories(cdlab_process PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_process PRIVATE cdlab_options)
