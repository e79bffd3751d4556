# fusion-v1 odometry engine: library, command-line tool, tests, benchmarks and fuzz targets.
# Nothing that ships is built with -march=native: the per-ISA kernel files get their own flags and
# the kernel path is chosen at run time (src/kernels/cpu_features.cpp).
cmake_minimum_required(VERSION 3.22)
project(fusion_odometry VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

option(FUSION_BUILD_TESTS "Build the doctest suite" ON)
option(FUSION_BUILD_BENCH "Build fusion_bench (Google Benchmark)" ON)
option(FUSION_BUILD_TOOLS "Build the fusion command-line tool" ON)
option(FUSION_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(FUSION_BUILD_DATA "Build the sensor/data library and its tools (needs OpenCV imgcodecs)" ON)
option(FUSION_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

if(FUSION_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_path(XSIMD_INCLUDE_DIR xsimd/xsimd.hpp REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)

add_compile_options(-Wall -Wextra -Wpedantic)

add_subdirectory(src)
if(FUSION_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(FUSION_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FUSION_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(FUSION_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()

# Installation: headers, the engine (its three layers and the interface) and data libraries, and a package config, so that another
# CMake project does `find_package(fusion_odometry)` and links `fusion::engine` (or `fusion::data`).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(FUSION_INSTALL_TARGETS fusion_kernels fusion_model fusion_odometer fusion_engine)
if(TARGET fusion_data)
  list(APPEND FUSION_INSTALL_TARGETS fusion_data fusion_opencv_imgcodecs)
endif()
install(TARGETS ${FUSION_INSTALL_TARGETS} EXPORT fusion_odometry_targets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/fusion DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT fusion_odometry_targets NAMESPACE fusion:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fusion_odometry)
configure_package_config_file(cmake/fusion_odometryConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/fusion_odometryConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fusion_odometry)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/fusion_odometryConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/fusion_odometryConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/fusion_odometryConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fusion_odometry)
