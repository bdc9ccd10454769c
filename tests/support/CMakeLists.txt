# Shared test support. cdlab_alloc_counter is an OBJECT library so its replacement allocation
# functions are always linked into the test binary that uses it.
add_library(cdlab_alloc_counter OBJECT alloc_counter.cpp)
target_include_directories(cdlab_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cdlab_alloc_counter PRIVATE cdlab_options)
