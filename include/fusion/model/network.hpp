// The fusion-v1 graph (docs/spec.md §5) built from a weight file: packed layers and preallocated buffers.
//
//   laser:  scans [L] x 2 -> (L, 2) * laser_scale -> 6 x [conv1d + ReLU (+ avg pool)] -> flatten
//           (position, channel) -> laser.fc + ReLU -> [laser_features]
//   camera: images [H][W][3] x 2 -> (H, W, 6) normalised -> 9 x [conv2d + bias + LeakyReLU 0.1]
//           -> flatten (h, w, c) -> camera.fc + ReLU -> [camera_features]
//   heads:  features = [camera | laser] -> fc1 + ReLU -> fc2 -> logits [K - 1] -> sigmoid ->
//           hard and soft decoding (ordinal.hpp)
// Every buffer is allocated at construction; `run` allocates nothing. One Network per thread.
#pragma once

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "fusion/kernels/aligned_buffer.hpp"
#include "fusion/kernels/avg_pool.hpp"
#include "fusion/kernels/conv2d.hpp"
#include "fusion/kernels/cpu_features.hpp"
#include "fusion/kernels/image_view.hpp"
#include "fusion/kernels/kernel_path.hpp"
#include "fusion/kernels/linear.hpp"
#include "fusion/kernels/worker_pool.hpp"
#include "fusion/model/model_config.hpp"
#include "fusion/model/network_options.hpp"

namespace fusion {

class WeightFile;

// The choice of ConvSelection (network_options.hpp) for Precision::bf16, with the bf16 Winograd
// algorithm (F(2x2, 3x3), src/kernels/winograd_conv.hpp) against the bf16 direct convolution: automatic takes the
// 3x3 stride-1 layers, and the 5x5 stride-2 ones (through the polyphase view: 36 / 25 more taps,
// then 2.25x fewer multiplications) only with at least 256 output channels, where the transforms of
// the 4 Cin virtual channels are spread over enough of the GEMM: conv3_1, conv4_1, conv5_1 and
// conv3 (Cout 256) run faster that way, conv2 (Cout 128) slower (fusion_bench layer_winograd_bf16/
// against layer_bf16/, the GEMM and the output transform fused per block: docs/performance.md).
bool winograd_bf16_pays(const Conv2dShape& shape);

// ConvSelection::automatic's rule for a layer whose Winograd algorithm applies: fp32 F(4x4) on at
// least kWinogradMinTiles tiles of its out_h x out_w output; bf16 F(2x2) where the direct
// convolution does not run on AMX (with amx asked) and winograd_bf16_pays; int8 never.
bool winograd_pays(const Conv2dShape& shape, ElementType element, std::size_t out_h, std::size_t out_w, bool amx);

// One frame's inputs; the sensors the model does not use may be left empty.
struct FrameInput {
  std::span<const float> scan_prev, scan_curr;            // [laser_length] mean ranges in m
  std::span<const std::uint8_t> image_prev, image_curr;  // [camera_height][camera_width][3] RGB
};

struct HeadOutput {
  std::span<const float> logits;         // [K - 1]
  std::span<const float> probabilities;  // [K - 1], sigmoid of the logits
  std::size_t rank = 0;                  // #{logit > 0}
  double hard = 0.0;                     // bin centre of the rank
  double soft = 0.0;                     // from the expected rank
  double flat_prior = 0.0;               // the training label prior divided out (ordinal.hpp); = soft
                                         // for a head whose file holds no prior (the rotation head)
  double spread = 0.0;                   // ordinal_spread, in bins (ordinal.hpp)
};

struct FrameOutput {
  HeadOutput rotation;     // delta_theta, rad
  HeadOutput translation;  // delta_d, m
};

// One layer of the graph as the benchmark and `fusion info` see it.
struct LayerInfo {
  std::string name;
  std::size_t flops = 0;  // per frame (of the direct convolution, whichever algorithm runs)
  std::string algorithm = "direct";  // "direct", "winograd_f4x4", "winograd_f2x2_bf16", "bf16" or "int8"
  ElementType element = ElementType::f32;
  std::string kernel;  // the registry name of the micro-kernel it runs (Winograd: the input transform)
};

class Network {
 public:
  explicit Network(const WeightFile& weights, const NetworkOptions& options = {});
  static Network load(const std::string& path, const NetworkOptions& options = {});

  Network(Network&&) = default;
  Network& operator=(Network&&) = default;

  const ModelConfig& config() const { return config_; }
  const KernelTable& kernels() const { return *kernels_; }
  int threads() const { return threads_; }
  Precision precision() const { return precision_; }
  void set_threads(int threads);

  // Runs one frame. Throws std::invalid_argument if a needed input is missing, has the wrong size
  // or holds a non-finite range. The spans of the result stay valid until the next run.
  const FrameOutput& run(const FrameInput& input);

  std::vector<LayerInfo> layers() const;

  // Per-layer wall time of the last run, when enabled (off by default; two clock reads per layer).
  // Names: "camera.input", each conv stage, "camera.fc", "laser.input", ..., "heads".
  void set_profiling(bool enabled) { profiling_ = enabled; }
  struct LayerTiming {
    std::string name;
    double ms = 0.0;
  };
  std::vector<LayerTiming> last_timings() const;
  std::size_t flops_per_frame() const;

 private:
  // One convolution of the graph, in the element type of its plan: its input and output views
  // are of that type (the last camera stage's output is fp32, for the Linear after it).
  struct ConvStage {
    std::string name;
    Conv2d conv;
    TensorView input, output;  // output: conv result (pool source when pooled)
    bool pooled = false;       // the laser's fp32 stages only
    AvgPoolShape pool;
    ImageView pooled_output;
  };
  struct Head {
    Linear fc1, fc2;
    AlignedFloats hidden, logits, probabilities;
    std::vector<double> inverse_prior;  // [K] 1 / prior_k, or empty: no prior in the file
  };

  void build_laser(const WeightFile& weights);
  void build_camera(const WeightFile& weights, ConvSelection selection, bool amx);
  // The two images normalised into conv1's input, in its element type E (through that type's
  // table); camera_input_ is the one of conv1's element type, chosen when the camera is built.
  template <ElementType E>
  static void write_camera_input(const Network& net, const std::uint8_t* prev, const std::uint8_t* curr,
                                 const TensorView& x);
  using CameraInputFn = void (*)(const Network&, const std::uint8_t*, const std::uint8_t*, const TensorView&);
  CameraInputFn camera_input_ = nullptr;
  void run_stages(std::vector<ConvStage>& stages, std::chrono::steady_clock::time_point& since);
  void run_head(Head& head, const OrdinalBins& bins, HeadOutput& out);

  ModelConfig config_;
  const KernelTable* kernels_ = nullptr;
  int threads_ = 2;
  Precision precision_ = Precision::f32;
  // The element type of camera.fc and laser.fc: bf16 for the bf16 precision, else fp32 (int8
  // quantises the convolutions only).
  ElementType fc_element() const { return precision_ == Precision::bf16 ? ElementType::bf16 : ElementType::f32; }
  // The element type of the camera convolutions: the precision's (the laser stays fp32).
  ElementType conv_element() const {
    return precision_ == Precision::int8 ? ElementType::int8
           : precision_ == Precision::bf16 ? ElementType::bf16 : ElementType::f32;
  }

  std::vector<AlignedFloats> buffers_;  // every activation buffer, owned here
  std::vector<ConvStage> laser_stages_, camera_stages_;
  Linear laser_fc_, camera_fc_;  // in bf16 for the bf16 precision, else fp32
  ImageView laser_flat_, camera_flat_;
  AlignedFloats features_;  // [camera_features | laser_features]
  Head rotation_, translation_;
  float camera_lut_[3][256] = {};  // normalised value of each 8-bit level, per RGB channel
  std::uint16_t camera_lut_bf16_[3][256] = {};
  std::uint8_t camera_lut_u8_[3][256] = {};  // Precision::int8: on conv1's input grid
  FrameOutput output_;

  static constexpr std::size_t kMaxTimings = 32;
  bool profiling_ = false;
  std::size_t timing_count_ = 0;
  std::array<const char*, kMaxTimings> timing_names_{};
  std::array<double, kMaxTimings> timing_ms_{};
  void mark(const char* name, std::chrono::steady_clock::time_point& since);
};

}  // namespace fusion
