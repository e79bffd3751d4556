// CPUID + XGETBV feature detection (see cpu_features.hpp). Compiled at the x86-64 baseline. On
// aarch64 there is nothing to detect: Advanced SIMD (NEON) is part of the architecture, so the
// neon64 path is the one path and the x86 extension checks answer false.
#include "fusion/kernels/cpu_features.hpp"

#include <cstdint>
#include <cstdlib>
#include <stdexcept>

#if defined(__x86_64__)
#include <cpuid.h>
#include <sys/syscall.h>
#include <unistd.h>
#elif !defined(__aarch64__)
#error "fusion: the kernel paths are built for x86-64 or aarch64 only"
#endif

namespace fusion {

std::string_view isa_name(Isa isa) {
  switch (isa) {
    case Isa::avx512: return "avx512";
    case Isa::avx2: return "avx2";
    case Isa::sse2: return "sse2";
    case Isa::neon64: return "neon64";
  }
  return "unknown";
}

#if defined(__aarch64__)

Isa detect_isa() { return Isa::neon64; }

Isa parse_isa(std::string_view name) {
  if (name == "neon64") return Isa::neon64;
  throw std::runtime_error("FUSION_ISA: expected one of neon64; found \"" + std::string(name) + "\"");
}

Isa selected_isa() {
  const char* forced = std::getenv("FUSION_ISA");
  if (forced != nullptr && *forced != '\0') return parse_isa(forced);
  return detect_isa();
}

bool cpuid_leaf7_bit(unsigned, unsigned, unsigned) { return false; }

bool amx_tiles_usable() { return false; }

bool cpu_has_avx512_bf16() { return false; }
bool cpu_has_avx512_vnni() { return false; }
bool cpu_has_avx_vnni() { return false; }
bool cpu_has_amx_bf16() { return false; }
bool cpu_has_amx_int8() { return false; }

std::vector<Isa> runnable_isas() { return {Isa::neon64}; }

#else  // x86-64

namespace {

std::uint64_t read_xcr0() {
  std::uint32_t eax = 0, edx = 0;
  __asm__ volatile("xgetbv" : "=a"(eax), "=d"(edx) : "c"(0));
  return (std::uint64_t(edx) << 32) | eax;
}

}  // namespace

Isa detect_isa() {
  unsigned eax, ebx, ecx, edx;
  if (!__get_cpuid(1, &eax, &ebx, &ecx, &edx)) return Isa::sse2;
  const bool osxsave = (ecx >> 27) & 1u;
  const bool avx = (ecx >> 28) & 1u;
  const bool fma = (ecx >> 12) & 1u;
  const bool f16c = (ecx >> 29) & 1u;
  if (!osxsave || !avx) return Isa::sse2;
  const std::uint64_t xcr0 = read_xcr0();
  const bool ymm_state = (xcr0 & 0x6) == 0x6;     // SSE and AVX state saved by the OS
  const bool zmm_state = (xcr0 & 0xe6) == 0xe6;   // plus opmask, ZMM_Hi256, Hi16_ZMM
  if (!ymm_state) return Isa::sse2;
  if (__get_cpuid_max(0, nullptr) < 7) return Isa::sse2;
  __cpuid_count(7, 0, eax, ebx, ecx, edx);
  const bool avx2 = (ebx >> 5) & 1u;
  const bool avx512f = (ebx >> 16) & 1u;
  const bool avx512dq = (ebx >> 17) & 1u;
  const bool avx512cd = (ebx >> 28) & 1u;
  const bool avx512bw = (ebx >> 30) & 1u;
  const bool avx512vl = (ebx >> 31) & 1u;
  if (!(avx2 && fma && f16c)) return Isa::sse2;
  if (zmm_state && avx512f && avx512dq && avx512cd && avx512bw && avx512vl) return Isa::avx512;
  return Isa::avx2;
}

Isa parse_isa(std::string_view name) {
  if (name == "avx512") return Isa::avx512;
  if (name == "avx2") return Isa::avx2;
  if (name == "sse2") return Isa::sse2;
  throw std::runtime_error("FUSION_ISA: expected one of avx512, avx2, sse2; found \"" +
                           std::string(name) + "\"");
}

Isa selected_isa() {
  const Isa best = detect_isa();
  const char* forced = std::getenv("FUSION_ISA");
  if (forced == nullptr || *forced == '\0') return best;
  const Isa wanted = parse_isa(forced);
  if (static_cast<int>(wanted) > static_cast<int>(best)) {
    throw std::runtime_error("FUSION_ISA: \"" + std::string(forced) +
                             "\" is not supported by this CPU (best available: " +
                             std::string(isa_name(best)) + ")");
  }
  return wanted;
}

bool cpuid_leaf7_bit(unsigned subleaf, unsigned reg, unsigned bit) {
  if (__get_cpuid_max(0, nullptr) < 7) return false;
  unsigned r[4];
  __cpuid_count(7, subleaf, r[0], r[1], r[2], r[3]);
  return (r[reg & 3] >> bit) & 1u;
}

bool amx_tiles_usable() {
  static const bool usable = [] {
    if (detect_isa() != Isa::avx512 || !cpuid_leaf7_bit(0, 3, 24)) return false;
    if ((read_xcr0() & (3u << 17)) != (3u << 17)) return false;
    constexpr long kArchGetXcompPerm = 0x1022, kArchReqXcompPerm = 0x1023, kXfeatureXtiledata = 18;
    if (syscall(SYS_arch_prctl, kArchReqXcompPerm, kXfeatureXtiledata) != 0) return false;
    unsigned long permitted = 0;
    if (syscall(SYS_arch_prctl, kArchGetXcompPerm, &permitted) != 0) return false;
    return ((permitted >> kXfeatureXtiledata) & 1u) != 0;
  }();
  return usable;
}

bool cpu_has_avx512_bf16() { return detect_isa() == Isa::avx512 && cpuid_leaf7_bit(1, 0, 5); }
bool cpu_has_avx512_vnni() { return detect_isa() == Isa::avx512 && cpuid_leaf7_bit(0, 2, 11); }
bool cpu_has_avx_vnni() { return detect_isa() != Isa::sse2 && cpuid_leaf7_bit(1, 0, 4); }
bool cpu_has_amx_bf16() { return cpuid_leaf7_bit(0, 3, 22) && amx_tiles_usable(); }
bool cpu_has_amx_int8() { return cpuid_leaf7_bit(0, 3, 25) && amx_tiles_usable(); }

std::vector<Isa> runnable_isas() {
  std::vector<Isa> out;
  for (int i = static_cast<int>(detect_isa()); i >= 0; --i) out.push_back(static_cast<Isa>(i));
  return out;
}

#endif

}  // namespace fusion
