# Cost of one plant sample (Ts = 0.1): CVODE plant versus the exact discrete recursion, at the
# blown-film size n = 45 and a large n = 1000. Prints the CVODE/exact ratios at the end.
add_executable(bench_plant bench_plant.cpp)
target_link_libraries(bench_plant PRIVATE cdlab_plant cdlab_core benchmark::benchmark cdlab_options)
