// The per-ISA micro-kernels, reached through one table of function pointers per kernel path
// (internal to the kernels library: kernel_path.hpp is what the operators' users see).
//
// Micro-kernels take pointers and sizes only: no allocation, no error paths, no threading. The
// operators around them (conv2d.hpp, linear.hpp, avg_pool.hpp) check shapes, pack weights at
// creation, split work over threads and call these. Names follow `<dtype>_<op>_<epilogue>_<tile>__<isa>`.
#pragma once

#include <cstddef>
#include <cstdint>

#include "fusion/kernels/cpu_features.hpp"
#include "fusion/kernels/kernel_path.hpp"  // Activation, kernel_table(Isa)

namespace fusion {

// One MR x NR tile of an implicit-GEMM convolution, C[m][n] = act(bias[n] + sum_k A[m][k] B[k][n]).
// Row m of A is the receptive field of one output pixel: `kernel_rows` runs of `row_run` contiguous
// floats (KW * Cin, channels innermost), run r starting at a_rows[m] + r * input_row_stride.
// B is one packed panel: [NR bias][kernel_rows * row_run][NR], zero-padded past Cout.
// Rows m >= m_valid must still point at readable memory (callers alias the last valid row) and are
// not stored; only the first n_valid columns of each C row are stored. Nothing is read past the
// runs of A and the panel of B.
struct ConvTileArgs {
  const float* const* a_rows;   // [MR]
  std::size_t kernel_rows;
  std::size_t row_run;
  std::size_t input_row_stride;  // floats
  const float* panel;            // [NR + K * NR], 64-byte aligned
  float* const* c_rows;          // [MR], each pointing at column n0 of an output pixel
  std::size_t m_valid;           // 1..MR
  std::size_t n_valid;           // 1..NR
  Activation activation;
  float slope;                   // leaky_relu: y = x < 0 ? slope * x : x
};
using ConvTileFn = void (*)(const ConvTileArgs&);

// Batch-1 linear rows: y[r] = act(bias[r] + dot(W[r][0..in), x)) for r in [row_begin, row_end).
// W is row-major [rows][in] with rows `row_stride` floats apart.
struct LinearArgs {
  const float* weight;
  std::size_t row_stride;
  const float* input;  // [in]
  std::size_t in;
  const float* bias;   // [rows]
  float* output;       // [rows]
  std::size_t row_begin;
  std::size_t row_end;
  Activation activation;
  float slope;
};
using LinearFn = void (*)(const LinearArgs&);

// Average pooling without padding over a channels-innermost image: out[oh][ow][c] = mean of the
// kernel_h x kernel_w window at (oh * stride_h, ow * stride_w). Row strides in floats.
struct AvgPoolArgs {
  const float* input;
  std::size_t input_row_stride;
  float* output;
  std::size_t output_row_stride;
  std::size_t out_height, out_width, channels;
  std::size_t kernel_h, kernel_w, stride_h, stride_w;
};
using AvgPoolFn = void (*)(const AvgPoolArgs&);

// y[i] = 1 / (1 + exp(-x[i])) for i < n; x and y may alias.
using SigmoidFn = void (*)(const float* x, float* y, std::size_t n);

// A register-only loop of independent FMAs (12 accumulators) for `iterations` steps: the machine's
// FMA peak for this path, as the benchmark measures it. Returns a value that depends on the work
// so the loop cannot be optimised away.
using FmaPeakFn = float (*)(std::size_t iterations);

// Winograd F(4x4, 3x3) transforms of one tile, over all channels (winograd_conv.hpp holds the
// algorithm; the GEMMs between the transforms are conv tiles with a 1x1 kernel). xi = 6 * row + col
// indexes the 36 positions of the 6x6 transformed tile.
//   input:  V[xi][c] = (B^T d B)[xi] of the 6x6 input patch d, channel by channel.
//   output: Y = A^T M A, a 4x4 tile per channel, then + bias[c] and the activation.
struct WinogradInputArgs {
  const float* const* patch;  // [36] the patch's pixels, row-major, each [channels] floats; pixels
                              // outside the image point at zeros
  std::size_t channels;
  float* v;                   // V[xi][c] at v + xi * v_stride + c
  std::size_t v_stride;
};
using WinogradInputFn = void (*)(const WinogradInputArgs&);

struct WinogradOutputArgs {
  const float* m;             // M[xi][c] at m + xi * m_stride + c
  std::size_t m_stride;
  const float* bias;          // [channels]
  float* const* out;          // [16] the 4x4 tile's output pixels, row-major; nullptr: outside the
                              // output, not stored
  std::size_t channels;
  Activation activation;
  float slope;
};
using WinogradOutputFn = void (*)(const WinogradOutputArgs&);

struct WinogradKernels {
  const char* input_name;
  WinogradInputFn input;
  const char* output_name;
  WinogradOutputFn output;
};

// One conv micro-kernel: MR rows x the table's NR columns.
struct ConvVariant {
  const char* name;  // e.g. "f32_conv_gemm_bias_act_13x32__avx512f"
  std::size_t mr;
  ConvTileFn tile;
};
inline constexpr std::size_t kMaxConvVariants = 4;
inline constexpr std::size_t kMaxMr = 16;

// The bf16 variant of the conv micro-kernel (conv2d_bf16.hpp): bf16 activations and weights read
// in pairs, fp32 accumulation, an fp32 or bf16 store.
struct Bf16ConvTileArgs {
  const std::uint16_t* const* a_rows;  // [MR], 4-byte aligned
  std::size_t kernel_rows;
  std::size_t row_run;                 // bf16 elements per kernel row, even
  std::size_t input_row_stride;        // elements
  const void* panel;                   // 64-byte aligned
  void* const* c_rows;                 // [MR]: std::uint16_t* (bf16 output) or float*
  bool output_bf16;
  std::size_t m_valid, n_valid;
  Activation activation;
  float slope;
};
using Bf16ConvTileFn = void (*)(const Bf16ConvTileArgs&);

// Winograd F(2x2, 3x3) transforms of one tile in bf16 (winograd_bf16_conv.hpp holds the algorithm),
// over all channels, in fp32 between a bf16 load and a bf16 (or fp32) store. xi = 4 * row + col
// indexes the 16 positions of the 4x4 transformed tile.
//   input:  V[xi][c] = (B^T d B)[xi] of the 4x4 bf16 input patch d, rounded to bf16.
//   output: Y = A^T M A, a 2x2 tile per channel from fp32 M, then + bias[c] and the activation.
struct Bf16WinogradInputArgs {
  const std::uint16_t* const* patch;  // [16] the patch's pixels, row-major, each [channels] bf16;
                                      // pixels outside the image point at zeros
  std::size_t channels;
  std::uint16_t* v;                   // V[xi][c] at v + xi * v_stride + c
  std::size_t v_stride;
};
using Bf16WinogradInputFn = void (*)(const Bf16WinogradInputArgs&);

struct Bf16WinogradOutputArgs {
  const float* m;            // M[xi][c] at m + xi * m_stride + c
  std::size_t m_stride;
  const float* bias;         // [channels]
  void* const* out;          // [4] the 2x2 tile's output pixels, row-major: std::uint16_t* (bf16
                             // output) or float*; nullptr: outside the output, not stored
  bool output_bf16;
  std::size_t channels;
  Activation activation;
  float slope;
};
using Bf16WinogradOutputFn = void (*)(const Bf16WinogradOutputArgs&);

// The bf16 Linear rows (linear.hpp, ElementType::bf16): y[r] = act(Σ_k w[r][k] x[k] + b[r]) for r in [row_begin,
// row_end), bf16 weights (rows of row_stride elements, zero past `in`) and input, fp32 accumulation.
struct Bf16LinearArgs {
  const std::uint16_t* weight;
  std::size_t row_stride;       // elements, a multiple of 32
  const std::uint16_t* input;   // [in]
  std::size_t in;
  const float* bias;            // [rows]
  float* output;                // [rows]
  std::size_t row_begin, row_end;
  Activation activation;
  float slope;
};
using Bf16LinearFn = void (*)(const Bf16LinearArgs&);

struct Bf16KernelTable {  // the element-type variant of one path's conv kernels
  std::size_t nr;  // 32
  struct Variant {
    const char* name;
    std::size_t mr;
    Bf16ConvTileFn tile;
  } conv[kMaxConvVariants];
  std::size_t conv_count;  // largest MR first
  const char* winograd_input_name;
  Bf16WinogradInputFn winograd_input;
  const char* winograd_output_name;
  Bf16WinogradOutputFn winograd_output;
  const char* linear_name;
  Bf16LinearFn linear;
};

const Bf16KernelTable& bf16_kernel_table_avx512();  // exported by kernels_avx512_bf16.cpp
// The bf16 kernels, or nullptr when this CPU lacks AVX512_BF16 (KernelTable::bf16 of the AVX-512 path).
const Bf16KernelTable* bf16_kernels();

// The bf16 convolution on Intel AMX tiles (kernels_amx_bf16.cpp; conv2d_bf16.hpp): one block of up
// to two runs of `rows` consecutive output pixels of one output row each, by the 32 channels of one
// panel ([32 f32 bias][K / 2][32][2] bf16, as the AVX512_BF16 kernel reads it). Each run is an A tile
// of `rows` pixels x 32 bf16 of K, read straight from the padded input at a constant pixel stride
// (no im2col); the panel's channel halves are two B tiles; four C tiles of fp32 accumulate
// (tdpbf16ps), then bias and activation in fp32, stored bf16 or fp32.
struct Bf16AmxConvArgs {
  const std::uint16_t* a[2];       // each run's first pixel's input at kernel row 0; a[1] nullptr: one run
  std::size_t a_pixel_stride;      // bytes between two consecutive output pixels' inputs (stride_w * Cin * 2)
  std::size_t kernel_rows;
  std::size_t row_run;             // bf16 elements per kernel row (KW * Cin), a multiple of 32
  std::size_t input_row_stride;    // elements
  const void* panel;               // 64-byte aligned
  void* c[2];                      // each run's first output pixel: std::uint16_t* (bf16 output) or float*
  std::size_t c_pixel_stride;      // elements between two consecutive output pixels
  std::size_t rows;                // pixels per run, 1..16
  std::size_t first_store[2];      // pixels of each run before this one are not stored (computed by another run)
  bool output_bf16;
  std::size_t n_valid;             // channels of the panel stored, 1..32
  Activation activation;
  float slope;
};
using Bf16AmxConvFn = void (*)(const Bf16AmxConvArgs&);
struct Bf16AmxKernels {
  const char* conv_name;
  Bf16AmxConvFn conv;
};
const Bf16AmxKernels& bf16_amx_kernels_avx512();  // exported by kernels_amx_bf16.cpp
// The AMX kernels, or nullptr unless this CPU has AMX-TILE, AMX-BF16 and AVX512_BF16 and Linux
// granted this process the tile data state (arch_prctl ARCH_REQ_XCOMP_PERM, asked once).
const Bf16AmxKernels* bf16_amx_kernels();

// The int8 variant of the conv micro-kernel (conv2d_int8.hpp): u8 activations (asymmetric, a
// zero point) and s8 weights (symmetric, per output channel) read in quads, exact s32 accumulation
// (`vpdpbusd`), then in fp32: y = multiplier[n] * acc + offset[n] (the panel's f32 row), the
// activation, and a u8 store requantized as clamp(round(y * output_inv_scale) + output_zero_point,
// 0, 255) or an fp32 store.
struct Int8ConvTileArgs {
  const std::uint8_t* const* a_rows;  // [MR]
  std::size_t kernel_rows;
  std::size_t row_run;                // bytes per kernel row, a multiple of 4
  std::size_t input_row_stride;       // bytes
  const void* panel;                  // [NR f32 offset][K / 4][NR][4] s8, 64-byte aligned
  const float* multiplier;            // [NR], this panel's
  void* const* c_rows;                // [MR]: std::uint8_t* (u8 output) or float*
  bool output_u8;
  float output_inv_scale;
  float output_zero_point;
  std::size_t m_valid, n_valid;
  Activation activation;
  float slope;
};
using Int8ConvTileFn = void (*)(const Int8ConvTileArgs&);

struct Int8KernelTable {  // the int8 conv kernels of one instruction set
  const char* isa_name;   // "avx512vnni", "avxvnni" or "avx2"
  std::size_t nr;         // 32 (avx512vnni) or 8 (avxvnni, avx2: the same panels)
  struct Variant {
    const char* name;
    std::size_t mr;
    Int8ConvTileFn tile;
  } conv[kMaxConvVariants];
  std::size_t conv_count;  // largest MR first
};

const Int8KernelTable& int8_kernel_table_avx512vnni();  // exported by kernels_avx512_vnni.cpp
const Int8KernelTable& int8_kernel_table_avxvnni();     // exported by kernels_avxvnni_int8.cpp
const Int8KernelTable& int8_kernel_table_avx2();        // exported by kernels_avx2_int8.cpp
// The int8 kernels of a kernel path: AVX512-VNNI on the avx512 path of a CPU that has it; else
// AVX-VNNI where the CPU has it, else the AVX2 ones, on the avx512 and avx2 paths (the same results,
// bit for bit); nullptr on sse2.
const Int8KernelTable* int8_kernels(Isa isa);
const Int8KernelTable* int8_kernels();  // of selected_isa()

// The int8 convolution on Intel AMX tiles (kernels_amx_int8.cpp; conv2d_int8.hpp): as
// Bf16AmxConvArgs, with A tiles of `rows` pixels x 64 u8 of K, B tiles of 16 K quads x 16 channels
// x 4 s8 from the same panels ([32 f32 offset][K / 4][32][4]), exact s32 accumulation (tdpbusd),
// and Int8ConvTileArgs' epilogue: the same results as the AVX512-VNNI kernel, bit for bit.
struct Int8AmxConvArgs {
  const std::uint8_t* a[2];        // each run's first pixel's input at kernel row 0; a[1] nullptr: one run
  std::size_t a_pixel_stride;      // bytes between two consecutive output pixels' inputs (stride_w * Cin)
  std::size_t kernel_rows;
  std::size_t row_run;             // bytes per kernel row (KW * Cin), a multiple of 64
  std::size_t input_row_stride;    // bytes
  const void* panel;               // 64-byte aligned
  const float* multiplier;         // [32], this panel's
  void* c[2];                      // each run's first output pixel: std::uint8_t* (u8 output) or float*
  std::size_t c_pixel_stride;      // elements between two consecutive output pixels
  std::size_t rows;                // pixels per run, 1..16
  std::size_t first_store[2];      // pixels of each run before this one are not stored
  bool output_u8;
  float output_inv_scale;
  float output_zero_point;
  std::size_t n_valid;             // channels of the panel stored, 1..32
  Activation activation;
  float slope;
};
using Int8AmxConvFn = void (*)(const Int8AmxConvArgs&);
struct Int8AmxKernels {
  const char* conv_name;
  Int8AmxConvFn conv;
};
const Int8AmxKernels& int8_amx_kernels_avx512();  // exported by kernels_amx_int8.cpp
// The AMX kernels, or nullptr unless this CPU has AMX-TILE, AMX-INT8 and AVX512-VNNI (the path the
// int8 layers AMX does not take run on) and Linux granted the tile data state (amx_tiles_usable()).
const Int8AmxKernels* int8_amx_kernels();

struct KernelTable {
  Isa isa;
  std::size_t nr;                          // conv tile columns, common to all variants
  ConvVariant conv[kMaxConvVariants];      // largest MR first
  std::size_t conv_count;
  const char* linear_name;
  LinearFn linear;
  const char* avg_pool_name;
  AvgPoolFn avg_pool;
  const char* sigmoid_name;
  SigmoidFn sigmoid;
  FmaPeakFn fma_peak;
  std::size_t fma_peak_flops_per_iteration;  // 12 accumulators x lanes x 2
  WinogradKernels winograd;
  // The path's bf16 conv kernels, or nullptr for none: a function, since whether the CPU can run
  // them (AVX512_BF16) is known at run time; it returns nullptr on a CPU without. Only the AVX-512
  // path has them; FUSION_ISA=avx2 or sse2 with --precision bf16 is refused naming the path.
  const Bf16KernelTable* (*bf16)() = nullptr;
};

// Of `count` variants (each with an `mr`, largest first), the one that wastes the fewest rows on M
// output pixels (ceil(M / MR) * MR), the larger MR on a tie: 13 divides every camera layer's M of
// the paper network, 7 its conv6 (M = 14).
template <class Variant>
const Variant& least_waste_variant(const Variant* variants, std::size_t count, std::size_t m) {
  const Variant* best = &variants[0];
  std::size_t best_rows = (m + best->mr - 1) / best->mr * best->mr;
  for (std::size_t i = 1; i < count; ++i) {
    const std::size_t rows = (m + variants[i].mr - 1) / variants[i].mr * variants[i].mr;
    if (rows < best_rows) {
      best = &variants[i];
      best_rows = rows;
    }
  }
  return *best;
}
inline const ConvVariant& conv_variant_for(const KernelTable& table, std::size_t m) {
  return least_waste_variant(table.conv, table.conv_count, m);
}

// Each per-ISA file exports exactly one of these; an x86-64 build has the first three, an aarch64
// build the last.
const KernelTable& kernel_table_sse2();
const KernelTable& kernel_table_avx2();
const KernelTable& kernel_table_avx512();
const KernelTable& kernel_table_neon64();

}  // namespace fusion
