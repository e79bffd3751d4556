# libFuzzer targets (clang only): configure a separate build with
#   CXX=clang++ cmake -S . -B build-fuzz -DFUSION_BUILD_FUZZ=ON -DFUSION_BUILD_TESTS=OFF -DFUSION_BUILD_BENCH=OFF -DFUSION_BUILD_TOOLS=OFF
# and run e.g. build-fuzz/fuzz/fuzz_weight_file -max_total_time=60 fuzz/corpus/weight_file
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "FUSION_BUILD_FUZZ needs clang++ (libFuzzer)")
endif()
add_executable(fuzz_weight_file fuzz_weight_file.cpp)
target_compile_options(fuzz_weight_file PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(fuzz_weight_file PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(fuzz_weight_file PRIVATE fusion_engine)
