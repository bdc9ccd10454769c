add_executable(bench_svd bench_svd.cpp)
target_link_libraries(bench_svd PRIVATE cdlab_svd cdlab_core benchmark::benchmark cdlab_options)
