# fusion_bench: Google Benchmark over the FMA peak, each layer of fusion-v1, and the whole frame.
find_package(benchmark REQUIRED)
add_executable(fusion_bench fusion_bench.cpp)
target_link_libraries(fusion_bench PRIVATE fusion_engine benchmark::benchmark)
