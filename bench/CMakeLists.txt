# fusion_bench: Google Benchmark over the FMA peak, each layer of fusion-v1, the whole frame, and
# (with the data library) the sensor pre-processing and the end-to-end frame from PNG and points.
find_package(benchmark REQUIRED)
add_executable(fusion_bench fusion_bench.cpp)
target_link_libraries(fusion_bench PRIVATE fusion_engine fusion_kernels_internal benchmark::benchmark)
if(TARGET fusion_data)
  target_sources(fusion_bench PRIVATE preprocessing_bench.cpp)
  target_link_libraries(fusion_bench PRIVATE fusion_data fusion_opencv_imgcodecs)
  target_compile_definitions(fusion_bench PRIVATE FUSION_BENCH_WITH_DATA=1)
endif()
# cpu_gap_probe: the time the machine takes from a spinning thread per CPU, and the frame tail it sets.
find_package(Threads REQUIRED)
add_executable(cpu_gap_probe cpu_gap_probe.cpp)
target_link_libraries(cpu_gap_probe PRIVATE Threads::Threads)
# cpu_speed_probe: how fast each CPU runs a fixed compute unit and a fixed memory unit, over time.
add_executable(cpu_speed_probe cpu_speed_probe.cpp)
target_link_libraries(cpu_speed_probe PRIVATE Threads::Threads)
