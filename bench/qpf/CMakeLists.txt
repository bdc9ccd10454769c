add_executable(bench_qpf bench_qpf.cpp)
target_link_libraries(bench_qpf PRIVATE cdlab_qpf cdlab_core benchmark::benchmark cdlab_options)
