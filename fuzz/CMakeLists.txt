# libFuzzer targets (clang only), one per reader: the weight file, Velodyne .bin (+ laser
# pre-processing), PNG (+ resize), the KITTI text files (poses, calib, times, timestamps) and the
# command line (fuzz_cli).
# Configure a separate build with
#   CXX=clang++ cmake -S . -B build-fuzz -DFUSION_BUILD_FUZZ=ON -DFUSION_BUILD_TESTS=OFF -DFUSION_BUILD_BENCH=OFF -DFUSION_BUILD_TOOLS=OFF
# and run e.g. build-fuzz/fuzz/fuzz_png -max_total_time=60 fuzz/corpus/png (tools/test.sh does).
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "FUSION_BUILD_FUZZ needs clang++ (libFuzzer)")
endif()
function(fusion_fuzz_target name)
  add_executable(${name} ${name}.cpp)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE ${ARGN})
endfunction()
fusion_fuzz_target(fuzz_weight_file fusion_engine)
if(TARGET fusion_data)
  fusion_fuzz_target(fuzz_velodyne_bin fusion_data)
  fusion_fuzz_target(fuzz_png fusion_data)
  fusion_fuzz_target(fuzz_kitti_text fusion_data)
endif()
# The command line: the tool's command files compiled into the fuzzer (fuzz_cli.cpp says what runs).
find_package(CLI11 QUIET)
find_package(nlohmann_json QUIET)
if(TARGET fusion_data AND TARGET fusion_sim AND CLI11_FOUND AND nlohmann_json_FOUND)
  include(${PROJECT_SOURCE_DIR}/cmake/FusionCliSources.cmake)
  fusion_fuzz_target(fuzz_cli)
  fusion_add_cli_commands(fuzz_cli)   # the same command list as the tool
endif()
