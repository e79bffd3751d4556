# The libraries, one per folder, in one chain (docs/engine.md "Layout"; tools/check_layers.py fails the tests
# when a file includes a header of a layer above its own):
#
#   fusion_kernels   kernels/    SIMD kernels per ISA, CPU detection, the worker pool
#   fusion_model     model/      model configuration, ordinal decoding, the weight file, the network
#   fusion_odometer  odometer/   laser pre-processing, area resize, poses, planar motion, ICP, fusion::Odometer
#   fusion_engine    (interface) the three above: what an embedding application links
#   fusion_data      data/       errors, KITTI readers, PNG, training caches, pose files, metrics
#   fusion_sim       sim/        the synthetic KITTI-format sequence generator
#
# Per-ISA kernel files are compiled with their own flags; each exports one kernel table and keeps
# everything else in an anonymous namespace (engine notes, ODR).
find_package(Threads REQUIRED)
set(FUSION_PUBLIC_INCLUDE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)

# The portable kernel sources (operators, packing, threading, detection) and, per architecture, the
# per-ISA files: on x86-64 SSE2, AVX2, AVX-512 (with its bf16, VNNI and AMX extensions) and the int8
# AVX2 and AVX-VNNI kernels; on aarch64 the NEON file only (docs/engine.md "Adding an architecture").
set(FUSION_KERNEL_SOURCES
  kernels/cpu_features.cpp
  kernels/kernel_table.cpp
  kernels/kernel_registry.cpp
  kernels/element_type.cpp
  kernels/conv2d.cpp
  kernels/direct_conv.cpp
  kernels/winograd_conv.cpp
  kernels/linear.cpp
  kernels/avg_pool.cpp
  kernels/worker_pool.cpp
)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64|ARM64)$")
  set(FUSION_ARCH aarch64)
  list(APPEND FUSION_KERNEL_SOURCES kernels/kernels_neon64.cpp)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(FUSION_ARCH x86_64)
  list(APPEND FUSION_KERNEL_SOURCES
    kernels/kernels_sse2.cpp
    kernels/kernels_avx2.cpp
    kernels/kernels_avx512.cpp
    kernels/kernels_avx512_bf16.cpp
    kernels/kernels_amx.cpp
    kernels/kernels_avx512_vnni.cpp
    kernels/kernels_avx2_int8.cpp
    kernels/kernels_avxvnni_int8.cpp
  )
else()
  message(FATAL_ERROR "fusion: kernel paths exist for x86_64 and aarch64, not for CMAKE_SYSTEM_PROCESSOR ${CMAKE_SYSTEM_PROCESSOR}")
endif()
add_library(fusion_kernels ${FUSION_KERNEL_SOURCES})
target_include_directories(fusion_kernels PUBLIC ${FUSION_PUBLIC_INCLUDE} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fusion_kernels PUBLIC OpenMP::OpenMP_CXX Threads::Threads)
# xsimd is header-only; its CMake target drags in an xtl link flag that Debian does not ship as a library.
target_include_directories(fusion_kernels SYSTEM PRIVATE ${XSIMD_INCLUDE_DIR})
if(FUSION_ARCH STREQUAL "x86_64")
  set_source_files_properties(kernels/kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-mf16c")
  set_source_files_properties(kernels/kernels_avx2_int8.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  set_source_files_properties(kernels/kernels_avxvnni_int8.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-mavxvnni")
  set_source_files_properties(kernels/kernels_avx512_bf16.cpp PROPERTIES
    COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>;-mavx512f;-mavx512bw;-mavx512vl;-mavx512dq;-mavx512bf16;-mfma")
  set_source_files_properties(kernels/kernels_amx.cpp PROPERTIES
    COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>;-mavx512f;-mavx512bw;-mavx512vl;-mavx512dq;-mavx512bf16;-mavx512vnni;-mamx-tile;-mamx-bf16;-mamx-int8")
  set_source_files_properties(kernels/kernels_avx512_vnni.cpp PROPERTIES
    COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>;-mavx512f;-mavx512bw;-mavx512vl;-mavx512dq;-mavx512vnni;-mfma")
  set_source_files_properties(kernels/kernels_avx512.cpp PROPERTIES
    COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>;-mavx512f;-mavx512cd;-mavx512bw;-mavx512dq;-mavx512vl;-mavx2;-mfma;-mf16c")
endif()

add_library(fusion_model
  model/model_config.cpp
  model/ordinal.cpp
  model/crc32.cpp
  model/half.cpp
  model/weight_file.cpp
  model/weight_writer.cpp
  model/golden_file.cpp
  model/network.cpp
)
target_include_directories(fusion_model PUBLIC ${FUSION_PUBLIC_INCLUDE})
target_link_libraries(fusion_model PUBLIC fusion_kernels)
# GCC 12 for aarch64 stops with an internal compiler error (vect_transform_reduction) vectorising the
# fmax reductions of golden_file.cpp's relative error; that file is checking code, not a frame's path.
if(FUSION_ARCH STREQUAL "aarch64" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(model/golden_file.cpp PROPERTIES COMPILE_OPTIONS "-fno-tree-vectorize")
endif()

add_library(fusion_odometer
  odometer/laser_scan.cpp
  odometer/area_resize.cpp
  odometer/image_change.cpp
  odometer/pose.cpp
  odometer/planar_motion.cpp
  odometer/icp_2d.cpp
  odometer/obstacle_scan.cpp
  odometer/scan_refinement.cpp
  odometer/scan_odometry.cpp
  odometer/odometer.cpp
)
target_include_directories(fusion_odometer PUBLIC ${FUSION_PUBLIC_INCLUDE})
target_link_libraries(fusion_odometer PUBLIC fusion_model)

# The kernels library's internal headers (src/kernels: the kernel tables and their argument structs,
# the registry, the per-element-type implementations behind Conv2d), for the white-box users in this
# tree: the tests, the benchmark and `fusion info`. Not installed.
add_library(fusion_kernels_internal INTERFACE)
target_include_directories(fusion_kernels_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fusion_kernels_internal INTERFACE fusion_kernels)

add_library(fusion_engine INTERFACE)
target_link_libraries(fusion_engine INTERFACE fusion_odometer fusion_model fusion_kernels)
foreach(lib kernels model odometer engine)
  add_library(fusion::${lib} ALIAS fusion_${lib})
  set_target_properties(fusion_${lib} PROPERTIES EXPORT_NAME ${lib})
endforeach()

# The data and simulator libraries need OpenCV imgcodecs (PNG), the simulator Eigen too; the engine neither.
if(FUSION_BUILD_DATA)
  include(${CMAKE_CURRENT_SOURCE_DIR}/data_library.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/sim_library.cmake)
endif()
