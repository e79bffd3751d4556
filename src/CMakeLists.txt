# The engine library `fusion_engine`. Per-ISA kernel files are compiled with their own flags; each
# exports one kernel table and keeps everything else in an anonymous namespace (engine notes, ODR).
add_library(fusion_engine
  kernels/cpu_features.cpp
  kernels/kernel_table.cpp
  kernels/kernels_sse2.cpp
  kernels/kernels_avx2.cpp
  kernels/kernels_avx512.cpp
  kernels/kernels_avx512_bf16.cpp
  kernels/conv2d_bf16.cpp
  kernels/conv2d.cpp
  kernels/linear.cpp
  kernels/avg_pool.cpp
  kernels/worker_pool.cpp
  weights/crc32.cpp
  weights/half.cpp
  weights/weight_file.cpp
  weights/weight_writer.cpp
  weights/golden_file.cpp
  network/model_config.cpp
  network/ordinal.cpp
  network/network.cpp
  sensors/laser_scan.cpp
  sensors/area_resize.cpp
  odometry/pose.cpp
  odometry/planar_motion.cpp
  odometer/odometer.cpp
)
add_library(fusion::engine ALIAS fusion_engine)
set_target_properties(fusion_engine PROPERTIES EXPORT_NAME engine)
target_include_directories(fusion_engine
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
find_package(Threads REQUIRED)
target_link_libraries(fusion_engine PUBLIC OpenMP::OpenMP_CXX Threads::Threads)
# xsimd is header-only; its CMake target drags in an xtl link flag that Debian does not ship as a library.
target_include_directories(fusion_engine SYSTEM PRIVATE ${XSIMD_INCLUDE_DIR})

set_source_files_properties(kernels/kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-mf16c")
set_source_files_properties(kernels/kernels_avx512_bf16.cpp PROPERTIES
  COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>;-mavx512f;-mavx512bw;-mavx512vl;-mavx512dq;-mavx512bf16;-mfma")
set_source_files_properties(kernels/kernels_avx512.cpp PROPERTIES
  COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>;-mavx512f;-mavx512cd;-mavx512bw;-mavx512dq;-mavx512vl;-mavx2;-mfma;-mf16c")

# Sensor pre-processing, KITTI readers, odometry and the simulator (their own library, which needs
# OpenCV imgcodecs; the engine library does not).
if(FUSION_BUILD_DATA)
  include(${CMAKE_CURRENT_SOURCE_DIR}/data_library.cmake OPTIONAL)
endif()

# The synthetic sequence generator (fusion sim).
include(${CMAKE_CURRENT_SOURCE_DIR}/sim_library.cmake OPTIONAL)
