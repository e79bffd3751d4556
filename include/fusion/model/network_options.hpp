// The options of the network (Network, and OdometerConfig::network): threads, kernel path,
// precision, convolution algorithm, AMX. A small header of its own, so that the embedding API
// (odometer.hpp) holds them without the network's kernel headers.
#pragma once

#include <cstddef>
#include <string_view>

#include "fusion/isa.hpp"

namespace fusion {

// f32: every layer in fp32 (the reference). bf16: the camera convolutions with bf16 activations
// and weights and fp32 accumulation (AVX512_BF16 only; twice the multiply rate; the accuracy cost
// is measured: docs/results.md), everything else fp32. int8: the camera convolutions with u8
// activations and s8 per-channel weights (src/kernels/direct_conv.hpp: AVX512-VNNI, or AVX2 at fp32 speed with
// the same results; a weight file calibrated by tools/export_weights.py --calibrate): conv1's input quantised from the exact range
// of the normalised pixels (its 6 channels padded to 8), every other conv's input from the file's
// camera_activation_ranges; conv6 writes fp32 for camera.fc. Everything else fp32.
enum class Precision { f32 = 0, bf16 = 1, int8 = 2 };
std::string_view precision_name(Precision precision);
Precision parse_precision(std::string_view name);  // "f32" | "bf16" | "int8"; throws std::invalid_argument

// Which fp32 camera layers run Winograd F(4x4, 3x3) (winograd_conv.hpp: the 3x3 stride-1 layers,
// and the 5x5 stride-2 ones through their polyphase view) instead of the direct GEMM.
// automatic: those with at least kWinogradMinTiles 4x4 output tiles. On the paper network that is
// conv2 (208 tiles), conv3 (52), conv3_1 (52) and conv4_1 (14), which Winograd runs faster; conv5_1
// (4 tiles) it runs slower: its 4x larger weights are read for too few tiles (fusion_bench
// layer_winograd/ against layer/: docs/performance.md).
// direct: none (the reference arithmetic). winograd: every layer it applies to. Precision::bf16
// follows the same choice with its own algorithm and rule (winograd_bf16_pays, network.hpp).
enum class ConvSelection { automatic = 0, direct = 1, winograd = 2 };
inline constexpr std::size_t kWinogradMinTiles = 12;
std::string_view conv_selection_name(ConvSelection selection);
ConvSelection parse_conv_selection(std::string_view name);  // "auto" | "direct" | "winograd"; throws std::invalid_argument

struct NetworkOptions {
  int threads = 2;
  bool force_isa = false;  // use `isa` instead of selected_isa()
  Isa isa = Isa::sse2;
  Precision precision = Precision::f32;
  ConvSelection conv = ConvSelection::automatic;
  // threads > 1: the team's threads are placed as worker_pool.hpp says: the workers kept off the CPU
  // the calling thread is on; a team thread whose CPU time stops while another has nothing left
  // (preempted by a neighbour) moved to that one's CPU, the caller only until its parallel step
  // ends and only to a CPU its affinity allows.
  // precision bf16 and int8: the camera convolutions that fit (Conv2d::direct_runs_on_amx: Cin
  // % 32 in bf16, % 64 in int8) on Intel AMX tiles where the CPU and Linux allow it (amx_tiles_usable();
  // bf16 direct under --conv auto: AMX direct runs faster than the AVX512_BF16 Winograd layers,
  // docs/performance.md; there is no Winograd on AMX tiles), else AVX512_BF16 and AVX512-VNNI.
  // false: those only (to compare them).
  bool amx = true;
};

}  // namespace fusion
