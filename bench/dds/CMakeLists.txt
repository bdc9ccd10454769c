add_executable(bench_dds_roundtrip bench_roundtrip.cpp)
target_link_libraries(bench_dds_roundtrip PRIVATE cdlab_dds cdlab_process benchmark::benchmark
                      cdlab_options)
