// Kernel-path selection: FUSION_ISA forces a lower path, refuses an unknown or unsupported one,
// and every table names its own ISA.
#include <doctest/doctest.h>

#include <cstdlib>
#include <string>

#include "fusion/kernels/cpu_features.hpp"
#include "fusion/kernels/kernel_table.hpp"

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
    const KernelTable& kt = kernel_table(isa);
    CHECK(kt.isa == isa);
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
  // The int8 table (AVX512-VNNI), where this CPU has it: named after its instruction set.
  if (const Int8KernelTable* i8 = int8_kernels()) {
    CHECK(std::string(i8->isa_name) == "avx512vnni");
    CHECK(i8->nr == 32);
    REQUIRE(i8->conv_count >= 1);
    for (std::size_t i = 0; i < i8->conv_count; ++i) {
      CHECK(std::string(i8->conv[i].name).find("int8_conv_") == 0);
      CHECK(std::string(i8->conv[i].name).find("__avx512vnni") != std::string::npos);
      if (i > 0) CHECK(i8->conv[i].mr < i8->conv[i - 1].mr);
    }
  }
}
