# Clients of a running run: `cdlab swap`, `cdlab pause`, `cdlab resume`, `cdlab status`.
add_library(cdlab_remote STATIC src/remote.cpp)
target_include_directories(cdlab_remote PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_remote PUBLIC cdlab_dds PRIVATE cdlab_options)
