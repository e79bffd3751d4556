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

# The engine alone (kernels, model, odometer) and a test binary of its tests: what a build for another
# architecture configures (cmake/aarch64-linux-gnu.cmake, tests/arm64_qemu.sh). No tool, benchmark,
# data or simulator library, so neither OpenCV nor Eigen is needed.
option(FUSION_ENGINE_ONLY "Build the engine libraries and their tests only" OFF)
if(FUSION_ENGINE_ONLY)
  set(FUSION_BUILD_BENCH OFF)
  set(FUSION_BUILD_TOOLS OFF)
  set(FUSION_BUILD_FUZZ OFF)
  set(FUSION_BUILD_DATA OFF)
endif()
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

# A cross build takes the header-only dependencies (xsimd, doctest, nlohmann/json: the same for every
# architecture) from the build machine, through a folder of links to those alone, so that none of the
# build machine's C library headers can shadow the target's.
if(CMAKE_CROSSCOMPILING)
  set(FUSION_HOST_INCLUDE_DIR "/usr/include" CACHE PATH "The build machine's header-only dependencies (cross builds)")
  set(FUSION_HOST_HEADERS "${PROJECT_BINARY_DIR}/host_headers")
  file(MAKE_DIRECTORY "${FUSION_HOST_HEADERS}")
  foreach(dir xsimd doctest nlohmann)
    if(EXISTS "${FUSION_HOST_INCLUDE_DIR}/${dir}" AND NOT EXISTS "${FUSION_HOST_HEADERS}/${dir}")
      file(CREATE_LINK "${FUSION_HOST_INCLUDE_DIR}/${dir}" "${FUSION_HOST_HEADERS}/${dir}" SYMBOLIC)
    endif()
  endforeach()
  find_path(XSIMD_INCLUDE_DIR xsimd/xsimd.hpp PATHS "${FUSION_HOST_HEADERS}" NO_DEFAULT_PATH NO_CMAKE_FIND_ROOT_PATH REQUIRED)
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
