// CPU feature detection and the choice of kernel path.
//
// The engine carries three kernel paths in one binary: AVX-512 (avx512f), AVX2 + FMA and a portable
// SSE2 path (the x86-64 baseline). `detect_isa()` reads CPUID and XGETBV itself (xsimd 8.1's own
// detection reads the wrong leaf and ignores XCR0). The environment variable FUSION_ISA
// (avx512 | avx2 | sse2) forces a path no higher than the machine supports, for tests and
// comparisons; asking for a higher one is an error, not a silent fallback.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "fusion/isa.hpp"  // Isa, isa_name, parse_isa

namespace fusion {

// What the CPU and the OS allow (CPUID feature bits and XCR0 register state), ignoring FUSION_ISA.
Isa detect_isa();

// The path to use: detect_isa(), lowered by FUSION_ISA when set. Throws std::runtime_error when
// FUSION_ISA names an unknown path or one this machine cannot run.
Isa selected_isa();

// CPUID leaf 7 (structured extended features), the given subleaf: bit `bit` of register `reg`
// (0 EAX, 1 EBX, 2 ECX, 3 EDX); false where the CPU has no leaf 7. The checks of the instruction-set
// extensions on top of a path (AVX512_BF16, AVX512-VNNI, AVX-VNNI) read it.
bool cpuid_leaf7_bit(unsigned subleaf, unsigned reg, unsigned bit);

// Intel AMX tiles: AMX-TILE (CPUID 7.0 EDX bit 24) on the avx512 path, the tile state enabled in
// XCR0 (bits 17 and 18), and Linux's permission for this process to use the tile data (asked for
// once, arch_prctl ARCH_REQ_XCOMP_PERM; Linux 5.16 and later grant it, older ones lack the call).
// The AMX-BF16 and AMX-INT8 instructions are checked on top (bits 22 and 25).
bool amx_tiles_usable();

// The instruction-set extensions of the bf16 and int8 element types, on top of a path:
// AVX512_BF16 (CPUID 7.1 EAX bit 5) and AVX512-VNNI (7.0 ECX bit 11) on the avx512 path, AVX-VNNI
// (7.1 EAX bit 4, the VEX-encoded vpdpbusd) on top of AVX2. False on other architectures.
bool cpu_has_avx512_bf16();
bool cpu_has_avx512_vnni();
bool cpu_has_avx_vnni();
// AMX-BF16 (CPUID 7.0 EDX bit 22) and AMX-INT8 (bit 25) with amx_tiles_usable().
bool cpu_has_amx_bf16();
bool cpu_has_amx_int8();

// Every path this machine can run, best first.
std::vector<Isa> runnable_isas();

}  // namespace fusion
