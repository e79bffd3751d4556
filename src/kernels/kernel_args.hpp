// What each micro-kernel operation takes: one argument struct and one function type per
// operation, whatever the element type (internal to the kernels library; kernel_path.hpp is what
// the operators' users see).
//
// Micro-kernels take pointers and sizes only: no allocation, no error paths, no threading. The
// operators around them (conv2d.hpp, linear.hpp, avg_pool.hpp) check shapes, pack weights at
// creation, split work over threads and call these. Names follow `<dtype>_<op>_<epilogue>_<tile>__<isa>`.
// Element types and their groups G (values per 4 bytes of K):
//   f32   fp32 values, G = 1
//   bf16  bf16 bits (std::uint16_t), G = 2: the pairs `vdpbf16ps` multiplies, fp32 accumulation
//   int8  u8 activations, s8 weights, G = 4: the quads `vpdpbusd` multiplies, exact s32 accumulation
#pragma once

#include <cstddef>
#include <cstdint>

#include "fusion/kernels/element_type.hpp"
#include "fusion/kernels/kernel_path.hpp"  // Activation

namespace fusion {

inline constexpr std::size_t kMaxConvVariants = 4;
inline constexpr std::size_t kMaxMr = 16;

// One MR x NR tile of an implicit-GEMM convolution, C[m][n] = act(bias[n] + sum_k A[m][k] B[k][n]).
// Row m of A is the receptive field of one output pixel: `kernel_rows` runs of `row_run`
// contiguous elements (KW * Cin, channels innermost), run r starting at a_rows[m] + r *
// input_row_stride. B is one packed panel: [NR f32 bias][K / G][NR][G], zero-padded past Cout.
// int8: the panel's f32 row is the offset, and y = multiplier[n] * acc + offset[n] before the
// activation (conv2d.hpp's quantisation); a u8 store is requantised as clamp(round(y *
// output_inv_scale) + output_zero_point, 0, 255).
// Rows m >= m_valid must still point at readable memory (callers alias the last valid row) and are
// not stored; only the first n_valid columns of each C row are stored. Nothing is read past the
// runs of A and the panel of B.
struct ConvTileArgs {
  const void* const* a_rows;     // [MR] of the element type; bf16 and int8: 4-byte groups
  std::size_t kernel_rows;
  std::size_t row_run;           // elements per kernel row (bf16: even, int8: a multiple of 4)
  std::size_t input_row_stride;  // elements
  const void* panel;             // 64-byte aligned
  const float* multiplier;       // int8: [NR], this panel's; nullptr otherwise
  void* const* c_rows;           // [MR], each at column n0 of an output pixel: float* or the element type
  ElementType output;            // f32, or the element type (bf16 or u8 store)
  float output_inv_scale;        // int8, u8 store
  float output_zero_point;
  std::size_t m_valid;           // 1..MR
  std::size_t n_valid;           // 1..NR
  Activation activation;
  float slope;                   // leaky_relu: y = x < 0 ? slope * x : x
};
using ConvTileFn = void (*)(const ConvTileArgs&);

// The convolution on Intel AMX tiles (bf16: tdpbf16ps, int8: tdpbusd): one block of up to two
// runs of `rows` consecutive output pixels of one output row each, by the 32 channels of one panel
// (the panels ConvTileArgs reads). Each run is an A tile of `rows` pixels x 64 bytes of K, read
// straight from the padded input at a constant pixel stride (no im2col); the panel's channel halves
// are two B tiles; four C tiles accumulate (fp32 or exact s32), then ConvTileArgs' epilogue.
struct AmxConvArgs {
  const void* a[2];                // each run's first pixel's input at kernel row 0; a[1] nullptr: one run
  std::size_t a_pixel_stride;      // bytes between two consecutive output pixels' inputs (stride_w * Cin * size)
  std::size_t kernel_rows;
  std::size_t row_run;             // elements per kernel row (KW * Cin), 64 bytes a step
  std::size_t input_row_stride;    // elements
  const void* panel;               // 64-byte aligned
  const float* multiplier;         // int8: [32], this panel's
  void* c[2];                      // each run's first output pixel: float* or the element type
  std::size_t c_pixel_stride;      // elements between two consecutive output pixels
  std::size_t rows;                // pixels per run, 1..16
  std::size_t first_store[2];      // pixels of each run before this one are not stored (computed by another run)
  ElementType output;
  float output_inv_scale;
  float output_zero_point;
  std::size_t n_valid;             // channels of the panel stored, 1..32
  Activation activation;
  float slope;
};
using AmxConvFn = void (*)(const AmxConvArgs&);

// Winograd F(m x m, 3x3) transforms of one tile, over all channels (winograd_conv.hpp holds the
// algorithm; f32 F(4x4), bf16 F(2x2)). N = m + 2 is the transformed tile's side; xi = N * row + col
// indexes its N * N positions.
//   input:  V[xi][c] = (B^T d B)[xi] of the N x N input patch d, channel by channel (bf16: in fp32
//           between a bf16 load and a bf16 store)
//   output: Y = A^T M A from fp32 M, an m x m tile per channel, then + bias[c] and the activation,
//           stored fp32 or in the element type
struct WinogradInputArgs {
  const void* const* patch;  // [N * N] the patch's pixels, row-major, each [channels] elements; pixels
                             // outside the image point at zeros
  std::size_t channels;
  void* v;                   // V[xi][c] at v + xi * v_stride + c (elements)
  std::size_t v_stride;
};
using WinogradInputFn = void (*)(const WinogradInputArgs&);

struct WinogradOutputArgs {
  const float* m;            // M[xi][c] at m + xi * m_stride + c
  std::size_t m_stride;
  const float* bias;         // [channels]
  void* const* out;          // [m * m] the tile's output pixels, row-major; nullptr: outside the
                             // output, not stored
  ElementType output;        // f32, or the element type
  std::size_t channels;
  Activation activation;
  float slope;
};
using WinogradOutputFn = void (*)(const WinogradOutputArgs&);

// Batch-1 linear rows: y[r] = act(bias[r] + dot(W[r][0..in), x)) for r in [row_begin, row_end), in
// fp32 accumulation. W is row-major [rows][in] with rows `row_stride` elements apart (bf16: a
// multiple of 32, zero past `in`); x of the element type.
struct LinearArgs {
  const void* weight;
  std::size_t row_stride;
  const void* input;   // [in]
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

}  // namespace fusion
