# Shared test support. cdlab_alloc_counter is an OBJECT library so its replacement allocation
# functions are always linked into the test binary that uses it.
add_library(cdlab_alloc_counter OBJECT alloc_counter.cpp)
target_include_directories(cdlab_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cdlab_alloc_counter PRIVATE cdlab_options)

# Header-only helpers of the controller unit tests: closed_loop.hpp (the paper's models and
# plants, an exact lockstep loop for any core::ControllerCore), controller_checks.hpp (the
# ControllerCore contract on misuse, allocations per step; needs cdlab_alloc_counter too) and
# settings_checks.hpp (contexts, SettingError keys, the registry).
add_library(cdlab_test_support INTERFACE)
target_include_directories(cdlab_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cdlab_test_support INTERFACE cdlab_core)
