# Cross-compiling for 64-bit Arm Linux with Debian's cross toolchain (crossbuild-essential-arm64);
# the test binaries run under qemu-user (ctest prefixes them with the emulator). The header-only
# dependencies come from the build machine (CMakeLists.txt, FUSION_HOST_HEADERS); nothing else is
# looked up outside the target's root. Used by tests/arm64_qemu.sh:
#   cmake -S . -B build-arm64 -DCMAKE_TOOLCHAIN_FILE=cmake/aarch64-linux-gnu.cmake -DFUSION_ENGINE_ONLY=ON
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)

set(FUSION_AARCH64_ROOT /usr/aarch64-linux-gnu)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64;-L;${FUSION_AARCH64_ROOT})

set(CMAKE_FIND_ROOT_PATH ${FUSION_AARCH64_ROOT})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
