# fusion_tests, the engine's part: the kernels of this build's paths against the naive references, CPU
# detection, the worker pool, ordinal decoding, the weight file, golden parity on the tiny fixtures of
# tests/golden, and the odometer layer (ICP, scan refinement and odometry, the obstacle scan,
# fusion::Odometer's edge rules), with their ctest suites. The whole of a build of the engine alone
# (FUSION_ENGINE_ONLY: another architecture, cross-built and run under its emulator,
# tests/arm64_qemu.sh); the full build (tests/CMakeLists.txt) adds the int8 kernel tests (x86-64
# kernels only) and the tests that read images through the data library (data_tests.cmake).
if(CMAKE_CROSSCOMPILING)
  # Header-only, from the build machine (the top-level CMakeLists.txt links them into FUSION_HOST_HEADERS).
  foreach(lib doctest nlohmann_json)
    add_library(${lib}::${lib} INTERFACE IMPORTED)
    target_include_directories(${lib}::${lib} SYSTEM INTERFACE "${FUSION_HOST_HEADERS}")
  endforeach()
else()
  find_package(doctest REQUIRED)
  find_package(nlohmann_json REQUIRED)   # support/tiny_config.hpp reads tools/fusionpy/test_configs.json
endif()
set(FUSION_TEST_CONFIGS "${PROJECT_SOURCE_DIR}/tools/fusionpy/test_configs.json")

add_executable(fusion_tests
  test_main.cpp
  test_cpu_features.cpp
  test_conv2d.cpp
  test_winograd_conv.cpp
  test_conv2d_bf16.cpp
  test_kernel_sweep.cpp
  test_worker_pool.cpp
  test_linear_pool_sigmoid.cpp
  test_ordinal.cpp
  test_weight_file.cpp
  test_golden.cpp
  test_icp_2d.cpp
  test_scan_refinement.cpp
  test_scan_odometry.cpp
  test_obstacle_scan.cpp
  test_odometer_edges.cpp
)
target_include_directories(fusion_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(fusion_tests PRIVATE FUSION_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                           FUSION_TEST_CONFIGS="${FUSION_TEST_CONFIGS}")
target_link_libraries(fusion_tests PRIVATE fusion_engine fusion_kernels_internal doctest::doctest nlohmann_json::nlohmann_json)

# ctest runs each through CMAKE_CROSSCOMPILING_EMULATOR when cross-built (the whole binary takes
# about 15 s under qemu-aarch64, the corruption sweeps included). A filter with a space must be one
# quoted argument: unquoted, CMake splits it and the suite runs only the cases before the space.
add_test(NAME kernels COMMAND fusion_tests --test-case=*conv*,*micro-kernel*,*registry*,*linear*,*pooling*,*sigmoid*,*FUSION_ISA*,*tables*)
add_test(NAME worker_pool COMMAND fusion_tests "--test-case=worker pool*,parallel_blocks*")
add_test(NAME weight_file COMMAND fusion_tests "--test-case=*crc32*,*half*,*valid file*,*truncation*,*flip*,*corruption*")
add_test(NAME golden COMMAND fusion_tests "--test-case=*golden*,*bit-identical*,*bf16 precision*,*bf16 conversion*,*int8 precision*")
add_test(NAME ordinal COMMAND fusion_tests "--test-case=*classes and decoding*")
add_test(NAME odometer COMMAND fusion_tests --test-case=odometer/*)
add_test(NAME all_tests_listed COMMAND fusion_tests)
