// Kernel-path selection: FUSION_ISA forces a lower path, refuses an unknown or unsupported one,
// and every table names its own ISA.
#include <doctest/doctest.h>

#include <cstdlib>
#include <string>

#include "fusion/kernels/cpu_features.hpp"
#include "kernels/kernel_table.hpp"

using namespace fusion;

namespace {
struct EnvGuard {
  std::string saved;
  bool had;
  EnvGuard() {
    const char* v = std::getenv("FUSION_ISA");
    had = v != nullptr;
    if (had) saved = v;
  }
  ~EnvGuard() {
    if (had) setenv("FUSION_ISA", saved.c_str(), 1);
    else unsetenv("FUSION_ISA");
  }
};
}  // namespace

#if defined(__aarch64__)
// aarch64 has one path, neon64 (Advanced SIMD is part of the architecture): FUSION_ISA names it or
// is refused, the x86-64 paths included; no int8 (or bf16) kernels.
TEST_CASE("FUSION_ISA selects, lowers and refuses") {
  EnvGuard guard;
  unsetenv("FUSION_ISA");
  CHECK(detect_isa() == Isa::neon64);
  CHECK(selected_isa() == Isa::neon64);
  setenv("FUSION_ISA", "neon64", 1);
  CHECK(selected_isa() == Isa::neon64);
  setenv("FUSION_ISA", "sse2", 1);
  CHECK_THROWS_WITH(selected_isa(), doctest::Contains("expected one of neon64; found \"sse2\""));
  setenv("FUSION_ISA", "avx9", 1);
  CHECK_THROWS_WITH(selected_isa(), doctest::Contains("expected one of neon64; found \"avx9\""));
}

TEST_CASE("kernel tables name their paths") {
  REQUIRE(runnable_isas().size() == 1);
  CHECK(runnable_isas().front() == Isa::neon64);
  const KernelTable& table = kernel_table(Isa::neon64);
  const ElementKernels& kt = table.of(ElementType::f32);
  CHECK(table.isa == Isa::neon64);
  CHECK(std::string(isa_name(table.isa)) == "neon64");
  REQUIRE(kt.conv_count >= 1);
  REQUIRE(kt.conv_count <= kMaxConvVariants);
  for (std::size_t i = 0; i < kt.conv_count; ++i) {
    CHECK(kt.conv[i].mr >= 1);
    CHECK(kt.conv[i].mr <= kMaxMr);
    CHECK(std::string(kt.conv[i].name).find("__neon64") != std::string::npos);
    if (i > 0) CHECK(kt.conv[i].mr < kt.conv[i - 1].mr);
  }
  CHECK(kt.nr % 4 == 0);
  CHECK_FALSE(table.of(ElementType::int8).runs);
  CHECK_FALSE(table.of(ElementType::bf16).runs);
  CHECK_FALSE(amx_tiles_usable());
}
#else
TEST_CASE("FUSION_ISA selects, lowers and refuses") {
  EnvGuard guard;
  unsetenv("FUSION_ISA");
  CHECK(selected_isa() == detect_isa());
  setenv("FUSION_ISA", "sse2", 1);
  CHECK(selected_isa() == Isa::sse2);
  setenv("FUSION_ISA", "avx9", 1);
  CHECK_THROWS_WITH(selected_isa(), doctest::Contains("expected one of avx512, avx2, sse2; found \"avx9\""));
  if (detect_isa() != Isa::avx512) {
    setenv("FUSION_ISA", "avx512", 1);
    CHECK_THROWS_WITH(selected_isa(), doctest::Contains("not supported by this CPU"));
  }
}

TEST_CASE("kernel tables name their paths") {
  for (Isa isa : runnable_isas()) {
    const KernelTable& table = kernel_table(isa);
    const ElementKernels& kt = table.of(ElementType::f32);
    CHECK(table.isa == isa);
    REQUIRE(kt.conv_count >= 1);
    REQUIRE(kt.conv_count <= kMaxConvVariants);
    for (std::size_t i = 0; i < kt.conv_count; ++i) {
      CHECK(kt.conv[i].mr >= 1);
      CHECK(kt.conv[i].mr <= kMaxMr);
      if (i > 0) CHECK(kt.conv[i].mr < kt.conv[i - 1].mr);
    }
    CHECK(kt.nr % 4 == 0);
  }
  CHECK(runnable_isas().back() == Isa::sse2);
  // The int8 tables: AVX512-VNNI where the avx512 path has it, else AVX-VNNI where the CPU has it,
  // else AVX2; none on sse2; each named after its instruction set.
  CHECK_FALSE(kernel_table(Isa::sse2).of(ElementType::int8).runs);
  for (Isa isa : runnable_isas()) {
    const ElementKernels& i8 = kernel_table(isa).of(ElementType::int8);
    if (isa == Isa::sse2) continue;
    REQUIRE(i8.runs);
    const std::string want = isa == Isa::avx512 && cpu_has_avx512_vnni() ? "avx512vnni"
                             : cpu_has_avx_vnni()                         ? "avxvnni"
                                                                          : "avx2";
    CHECK(std::string(i8.isa) == want);
    CHECK(i8.nr == (want == "avx512vnni" ? 32u : 8u));
    REQUIRE(i8.conv_count >= 1);
    for (std::size_t i = 0; i < i8.conv_count; ++i) {
      CHECK(std::string(i8.conv[i].name).find("int8_conv_") == 0);
      CHECK(std::string(i8.conv[i].name).find("__" + want) != std::string::npos);
      CHECK(i8.conv[i].mr <= kMaxMr);
      if (i > 0) CHECK(i8.conv[i].mr < i8.conv[i - 1].mr);
    }
  }
}
#endif
