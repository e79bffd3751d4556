# fusion_tests (doctest), run by ctest in suites; the AVX2 path is also run under
# `qemu-x86_64 -cpu Haswell` when qemu-user is installed, so no AVX-512 instruction can leak into it.
# The engine's tests and suites (engine_tests.cmake) are all a FUSION_ENGINE_ONLY build has.
include(${CMAKE_CURRENT_SOURCE_DIR}/engine_tests.cmake)
if(FUSION_ENGINE_ONLY)
  return()
endif()
target_sources(fusion_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/test_conv2d_int8.cpp)

# The shipped models (weights/): the engine against PyTorch on their golden frames (two frame pairs
# of the sequence along 07, exported with them by tools/train_shipped.sh), every kernel path.
if(TARGET fusion)
  foreach(kind fusion laser camera)
    add_test(NAME golden_shipped_${kind}
             COMMAND fusion golden ${PROJECT_SOURCE_DIR}/weights/fusion-v1-${kind}.fwt
                     ${PROJECT_SOURCE_DIR}/weights/fusion-v1-${kind}_golden.bin)
  endforeach()
  add_test(NAME golden_isa_env
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/golden_isa_env.sh $<TARGET_FILE:fusion>
                   ${PROJECT_SOURCE_DIR}/weights/fusion-v1-laser.fwt ${PROJECT_SOURCE_DIR}/weights/fusion-v1-laser_golden.bin)
endif()

find_program(QEMU_X86_64 qemu-x86_64)
if(QEMU_X86_64)
  add_test(NAME haswell_qemu COMMAND ${QEMU_X86_64} -cpu Haswell $<TARGET_FILE:fusion_tests>
           --test-case-exclude=*flip*,*truncation*)
endif()

# The aarch64 path: the engine cross-compiled (cmake/aarch64-linux-gnu.cmake) in a build folder of its
# own, its tests run under qemu-aarch64 (tests/arm64_qemu.sh); skipped without the cross toolchain.
add_test(NAME arm64_qemu COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/arm64_qemu.sh ${PROJECT_BINARY_DIR}/build-arm64)
set_tests_properties(arm64_qemu PROPERTIES SKIP_RETURN_CODE 77)

# Tests of the data library (readers, pre-processing, odometry) and of the simulator.
if(FUSION_BUILD_DATA)
  include(${CMAKE_CURRENT_SOURCE_DIR}/data_tests.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/sim_tests.cmake)
endif()

# PyTorch -> exporter -> engine parity on fresh random checkpoints (skipped without torch).
if(TARGET fusion)
add_test(NAME python_export_parity COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/python_export_parity.sh $<TARGET_FILE:fusion>)
add_test(NAME python_export_parity_paper COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/python_export_parity.sh $<TARGET_FILE:fusion> --paper)
set_tests_properties(python_export_parity python_export_parity_paper PROPERTIES SKIP_RETURN_CODE 77)
endif()

# No heap allocation per frame after warm-up (a binary of its own: it interposes malloc, which
# AddressSanitizer owns, so not in a sanitizer build).
if(NOT FUSION_SANITIZE)
  add_executable(fusion_no_allocation_test test_no_allocation.cpp)
  target_compile_definitions(fusion_no_allocation_test PRIVATE FUSION_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                             FUSION_TEST_CONFIGS="${FUSION_TEST_CONFIGS}")
  target_include_directories(fusion_no_allocation_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(fusion_no_allocation_test PRIVATE fusion_engine nlohmann_json::nlohmann_json)
  add_test(NAME no_allocation_per_frame COMMAND fusion_no_allocation_test)
endif()

# The include chain (src/CMakeLists.txt): no file includes a header of a layer above its own, and
# the check does catch a deliberate wrong-way include in a copy of the tree.
add_test(NAME include_layers COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/include_layers.sh ${PROJECT_SOURCE_DIR})
# The public surface stays small: `#include "fusion/odometer.hpp"`, preprocessed by the build's
# compiler, reaches no header of include/fusion/kernels/ and at most 700 lines of project headers,
# and the check catches odometer.hpp including the network again (in a copy of the headers).
add_test(NAME public_surface COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/public_surface.py ${CMAKE_CXX_COMPILER}
                                     ${PROJECT_SOURCE_DIR})

# tools/train.py end to end on tiny synthetic caches: each kind, resume, two-stage init, export
# (skipped without torch).
add_test(NAME train_smoke COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/train_smoke.sh ${CMAKE_CURRENT_BINARY_DIR}/train_smoke)
set_tests_properties(train_smoke PROPERTIES SKIP_RETURN_CODE 77)
# tools/train.py under torchrun (2 processes, gloo) against one process: weights, logs, gradients,
# resume (skipped without torch.distributed). Serial: torchrun --standalone takes port 29400.
add_test(NAME train_ddp COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/train_ddp.sh ${CMAKE_CURRENT_BINARY_DIR}/train_ddp)
set_tests_properties(train_ddp PROPERTIES SKIP_RETURN_CODE 77 RUN_SERIAL TRUE PROCESSORS 2)

# `fusion run` and the time between frames: dropped frames estimated, timestamps in the wrong unit
# or at the wrong rate refused before the first frame.
if(TARGET fusion)
  add_test(NAME run_frame_timing COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_frame_timing.sh $<TARGET_FILE:fusion>
                                          ${CMAKE_CURRENT_BINARY_DIR}/run_frame_timing)
  # `fusion run` on hostile inputs and outputs: one bad file loses one frame, hostile image headers,
  # clobbered or failed outputs, NaN options, short paths, single-sensor statuses.
  add_test(NAME run_hostile_inputs COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_hostile_inputs.sh $<TARGET_FILE:fusion>
                                            ${CMAKE_CURRENT_BINARY_DIR}/run_hostile_inputs)
endif()

# Python unit tests (tests/python, pytest; skipped without torch or pytest).
add_test(NAME python_unit COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/python_unit.sh ${CMAKE_CURRENT_BINARY_DIR}/python_unit)
set_tests_properties(python_unit PROPERTIES SKIP_RETURN_CODE 77)

# find_package(fusion_odometry) from an installed tree: examples/ecu_loop builds and runs against it.
if(TARGET fusion_data AND TARGET fusion)
  add_test(NAME install_example COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_example.sh ${PROJECT_BINARY_DIR} $<TARGET_FILE:fusion>)
endif()
