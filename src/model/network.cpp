// Building and running the fusion-v1 graph (see network.hpp).
#include "fusion/model/network.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "fusion/kernels/parallel_blocks.hpp"
#include "fusion/kernels/worker_pool.hpp"
#include "fusion/model/ordinal.hpp"
#include "fusion/model/weight_file.hpp"

namespace fusion {
namespace {

// The camera input: two RGB images [H][W][3] u8 -> [H][W][6] normalised values (prev RGB, curr RGB)
// through the per-channel lookup table of the element type (float, or bf16 bits).
// `pixel_stride` elements a pixel: 6, or 8 for the int8 conv1 (channels 6 and 7 keep the zero point).
template <class Elem>
// Rows split over the threads (each row's lookups are independent: any split gives the same bytes).
void normalise_images(const std::uint8_t* prev, const std::uint8_t* curr, std::size_t h, std::size_t w,
                      const Elem (&lut)[3][256], Elem* out, std::size_t row_stride, int threads,
                      std::size_t pixel_stride = 6) {
  parallel_blocks(threads, h, [&](std::size_t r0, std::size_t r1) {
    for (std::size_t r = r0; r < r1; ++r) {
      Elem* row = out + r * row_stride;
      const std::uint8_t* p = prev + r * w * 3;
      const std::uint8_t* q = curr + r * w * 3;
      for (std::size_t c = 0; c < w; ++c) {
        Elem* px = row + c * pixel_stride;
        for (std::size_t j = 0; j < 3; ++j) {
          px[j] = lut[j][p[3 * c + j]];
          px[3 + j] = lut[j][q[3 * c + j]];
        }
      }
    }
  });
}

// A zeroed buffer for an H x W x C activation with a border of pad_h rows and pad_w columns.
ImageView padded_view(std::vector<AlignedFloats>& buffers, std::size_t h, std::size_t w, std::size_t c,
                      std::size_t pad_h, std::size_t pad_w) {
  const std::size_t row_stride = (w + 2 * pad_w) * c;
  buffers.emplace_back((h + 2 * pad_h) * row_stride);
  float* base = buffers.back().data();
  return ImageView{base + pad_h * row_stride + pad_w * c, h, w, c, row_stride};
}

void check_scan(std::span<const float> scan, std::size_t length, const char* name) {
  if (scan.size() != length)
    throw std::invalid_argument(std::string(name) + ": expected " + std::to_string(length) + " ranges, found " +
                                std::to_string(scan.size()));
  for (std::size_t i = 0; i < length; ++i)
    if (!std::isfinite(scan[i]))
      throw std::invalid_argument(std::string(name) + "[" + std::to_string(i) + "]: expected a finite range, found " +
                                  (std::isnan(scan[i]) ? "NaN" : "infinity"));
}

void check_image(std::span<const std::uint8_t> image, std::size_t h, std::size_t w, const char* name) {
  if (image.size() != h * w * 3)
    throw std::invalid_argument(std::string(name) + ": expected " + std::to_string(h) + " x " + std::to_string(w) +
                                " x 3 = " + std::to_string(h * w * 3) + " bytes (RGB), found " + std::to_string(image.size()));
}

Bf16ImageView padded_view_bf16(std::vector<AlignedFloats>& buffers, std::size_t h, std::size_t w, std::size_t c,
                               std::size_t pad_h, std::size_t pad_w) {
  const std::size_t row_stride = (w + 2 * pad_w) * c;
  buffers.emplace_back(((h + 2 * pad_h) * row_stride + 1) / 2);
  auto* base = reinterpret_cast<std::uint16_t*>(buffers.back().data());
  return Bf16ImageView{base + pad_h * row_stride + pad_w * c, h, w, c, row_stride};
}

// A u8 buffer for an H x W x C activation with a border, every byte the zero point of its grid
// (the quantised 0 that the int8 convolution's padding must read).
U8ImageView padded_view_u8(std::vector<AlignedFloats>& buffers, std::size_t h, std::size_t w, std::size_t c,
                           std::size_t pad_h, std::size_t pad_w, std::uint8_t zero_point) {
  const std::size_t row_stride = (w + 2 * pad_w) * c;
  const std::size_t bytes = (h + 2 * pad_h) * row_stride;
  buffers.emplace_back((bytes + 3) / 4);
  auto* base = reinterpret_cast<std::uint8_t*>(buffers.back().data());
  std::fill(base, base + bytes, zero_point);
  return U8ImageView{base + pad_h * row_stride + pad_w * c, h, w, c, row_stride};
}

// A padded activation buffer of any element type (int8: on grid q, every byte of the border its
// zero point).
TensorView padded_tensor(std::vector<AlignedFloats>& buffers, ElementType element, std::size_t h, std::size_t w,
                         std::size_t c, std::size_t pad, QuantParams q = {}) {
  switch (element) {
    case ElementType::bf16: return padded_view_bf16(buffers, h, w, c, pad, pad);
    case ElementType::int8:
      return TensorView(padded_view_u8(buffers, h, w, c, pad, pad, static_cast<std::uint8_t>(q.zero_point)), q);
    case ElementType::f32: break;
  }
  return padded_view(buffers, h, w, c, pad, pad);
}

}  // namespace

std::string_view precision_name(Precision precision) {
  switch (precision) {
    case Precision::bf16: return "bf16";
    case Precision::int8: return "int8";
    case Precision::f32: break;
  }
  return "f32";
}

Precision parse_precision(std::string_view name) {
  if (name == "f32") return Precision::f32;
  if (name == "bf16") return Precision::bf16;
  if (name == "int8") return Precision::int8;
  throw std::invalid_argument("precision: expected f32, bf16 or int8, found \"" + std::string(name) + "\"");
}

std::string_view conv_selection_name(ConvSelection selection) {
  switch (selection) {
    case ConvSelection::direct: return "direct";
    case ConvSelection::winograd: return "winograd";
    case ConvSelection::automatic: break;
  }
  return "auto";
}

ConvSelection parse_conv_selection(std::string_view name) {
  if (name == "auto") return ConvSelection::automatic;
  if (name == "direct") return ConvSelection::direct;
  if (name == "winograd") return ConvSelection::winograd;
  throw std::invalid_argument("conv: expected auto, direct or winograd, found \"" + std::string(name) + "\"");
}

Network Network::load(const std::string& path, const NetworkOptions& options) {
  return Network(WeightFile::load(path), options);
}

Network::Network(const WeightFile& weights, const NetworkOptions& options) : config_(weights.config()) {
  kernels_ = &kernel_table(options.force_isa ? options.isa : selected_isa());
  set_threads(options.threads);
  precision_ = options.precision;
  const std::string path_name(isa_name(kernel_path_isa(*kernels_)));
  if (precision_ == Precision::bf16 && !kernel_path_runs(*kernels_, ElementType::bf16))
    throw std::invalid_argument(std::string("precision bf16: expected a CPU with AVX512_BF16 on the avx512 path, found ") +
                                (cpu_has_avx512_bf16() ? "the " + path_name + " path" : "no AVX512_BF16"));
  if (precision_ == Precision::int8 && config_.has_camera()) {
    if (!kernel_path_runs(*kernels_, ElementType::int8))
      throw std::invalid_argument("precision int8: expected the avx512 or avx2 kernel path, found the " + path_name +
                                  " path");
    if (!config_.int8_calibrated())
      throw std::invalid_argument(weights.source() +
                                  ": camera_activation_ranges: expected the calibrated ranges that precision int8 "
                                  "needs (tools/export_weights.py --calibrate CACHE), found none (all zero)");
  }
  features_ = AlignedFloats(config_.head_input());
  if (config_.has_laser()) build_laser(weights);
  if (config_.has_camera()) build_camera(weights, options.conv, options.amx);
  for (Head* head : {&rotation_, &translation_}) {
    const bool rot = head == &rotation_;
    const std::string n = rot ? "head_rotation" : "head_translation";
    const std::size_t outputs = (rot ? config_.rotation : config_.translation).classes - 1;
    head->fc1 = Linear(*kernels_, config_.head_hidden, config_.head_input(), weights.values(n + ".fc1.weight").data(),
                       weights.values(n + ".fc1.bias").data(), Activation::relu);
    head->fc2 = Linear(*kernels_, outputs, config_.head_hidden, weights.values(n + ".fc2.weight").data(),
                       weights.values(n + ".fc2.bias").data(), Activation::none);
    head->hidden = AlignedFloats(config_.head_hidden);
    head->logits = AlignedFloats(outputs);
    head->probabilities = AlignedFloats(outputs);
    if (!rot && config_.translation_prior)
      for (float log_prior : weights.values("head_translation.log_prior"))
        head->inverse_prior.push_back(std::exp(-double(log_prior)));
  }
  if (config_.has_camera()) {
    for (std::size_t c = 0; c < 3; ++c)
      for (int v = 0; v < 256; ++v) {
        camera_lut_[c][v] = static_cast<float>((v / 255.0 - double(config_.camera_mean[c])) / double(config_.camera_std[c]));
        camera_lut_bf16_[c][v] = float_to_bf16(camera_lut_[c][v]);
        camera_lut_u8_[c][v] = camera_stages_.front().input.quant.quantize(camera_lut_[c][v]);
      }
    const ElementType conv1 = camera_stages_.front().input.element;
    camera_input_ = conv1 == ElementType::int8   ? &write_camera_input<ElementType::int8>
                    : conv1 == ElementType::bf16 ? &write_camera_input<ElementType::bf16>
                                                 : &write_camera_input<ElementType::f32>;
  }
}

bool winograd_bf16_pays(const Conv2dShape& shape) {
  if (shape.kernel_h == 3 && shape.stride_h == 1) return true;
  return shape.kernel_h == 5 && shape.stride_h == 2 && shape.out_channels >= 256;  // the transforms amortised over Cout
}

bool winograd_pays(const Conv2dShape& shape, ElementType element, std::size_t out_h, std::size_t out_w, bool amx) {
  switch (element) {
    case ElementType::f32: return Conv2d::winograd_tiles(element, out_h, out_w) >= kWinogradMinTiles;
    case ElementType::bf16: return !(amx && Conv2d::direct_runs_on_amx(shape, element)) && winograd_bf16_pays(shape);
    case ElementType::int8: break;
  }
  return false;
}

void Network::set_threads(int threads) {
  if (threads < 1 || threads > 256)
    throw std::invalid_argument("threads: expected 1..256, found " + std::to_string(threads));
  threads_ = threads;
}

void Network::build_laser(const WeightFile& weights) {
  const std::vector<LayerSize> sizes = laser_layer_sizes(config_);
  std::size_t length = config_.laser_length, channels = config_.laser_channels;
  ImageView input = padded_view(buffers_, 1, length, channels, 0, config_.laser_convs[0].padding);
  for (std::size_t i = 0; i < kLaserConvCount; ++i) {
    const LaserConvSpec& s = config_.laser_convs[i];
    ConvStage st;
    st.name = "laser.conv" + std::to_string(i + 1);
    const Conv2dShape shape{channels, s.out_channels, 1, s.kernel, 1, s.stride, 0, s.padding};
    st.conv = Conv2d(*kernels_, shape, weights.values(st.name + ".weight").data(), weights.values(st.name + ".bias").data(),
                     Activation::relu);
    st.input = input;
    const std::size_t conv_length = conv_output_size(length, s.kernel, s.stride, s.padding);
    const bool last = i + 1 == kLaserConvCount;
    const std::size_t next_pad = last ? 0 : config_.laser_convs[i + 1].padding;
    st.pooled = s.pool > 0;
    if (st.pooled) {
      st.output = padded_view(buffers_, 1, conv_length, s.out_channels, 0, 0);
      st.pool = AvgPoolShape{1, s.pool, 1, s.pool};
      st.pooled_output = padded_view(buffers_, 1, sizes[i].width, s.out_channels, 0, next_pad);
      input = st.pooled_output;
    } else {
      st.output = padded_view(buffers_, 1, conv_length, s.out_channels, 0, next_pad);
      input = st.output.f32();
    }
    length = sizes[i].width;
    channels = s.out_channels;
    laser_stages_.push_back(std::move(st));
  }
  laser_flat_ = input;
  laser_fc_ = Linear(*kernels_, config_.laser_features, length * channels, weights.values("laser.fc.weight").data(),
                     weights.values("laser.fc.bias").data(), Activation::relu, 0.0f, fc_element());
}

void Network::build_camera(const WeightFile& weights, ConvSelection selection, bool amx) {
  const ElementType element = conv_element();
  const std::size_t group = Conv2d::channel_group(element);
  std::size_t h = config_.camera_height, w = config_.camera_width, channels = config_.camera_channels;
  // conv1's input is written here, padded to whole groups (zero weights for the extra channels);
  // every other conv reads its input as the layer before wrote it, in whole groups.
  for (std::size_t i = 1; i < kCameraConvCount; ++i)
    if (config_.camera_convs[i - 1].out_channels % group != 0)
      throw std::invalid_argument("precision " + std::string(precision_name(precision_)) + ": camera." +
                                  std::string(kCameraConvNames[i]) + " has " +
                                  std::to_string(config_.camera_convs[i - 1].out_channels) +
                                  " input channels; expected a multiple of " + std::to_string(group));
  const std::size_t pad0 = config_.camera_convs[0].padding;
  // conv1's input grid (the int8 plan's): the normalised value of every 8-bit level of every channel.
  float lo = 0.0f, hi = 0.0f;
  for (std::size_t c = 0; c < 3; ++c)
    for (double v : {0.0, 1.0}) {
      const float x = static_cast<float>((v - double(config_.camera_mean[c])) / double(config_.camera_std[c]));
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
  QuantParams input_q = QuantParams::from_range(lo, hi);
  TensorView input = padded_tensor(buffers_, element, h, w, (channels + group - 1) / group * group, pad0, input_q);
  std::vector<float> padded_weight;
  for (std::size_t i = 0; i < kCameraConvCount; ++i) {
    const CameraConvSpec& s = config_.camera_convs[i];
    ConvStage st;
    st.name = "camera." + std::string(kCameraConvNames[i]);
    Conv2dShape shape{channels, s.out_channels, s.kernel, s.kernel, s.stride, s.stride, s.padding, s.padding};
    const float* weight = weights.values(st.name + ".weight").data();
    const float* bias = weights.values(st.name + ".bias").data();
    const bool last = i + 1 == kCameraConvCount;
    const std::size_t in_h = h, in_w = w;
    h = conv_output_size(h, s.kernel, s.stride, s.padding);
    w = conv_output_size(w, s.kernel, s.stride, s.padding);
    ConvPlan plan{ConvAlgorithm::direct, in_h, in_w, element, amx, input_q};
    if (Conv2d::winograd_applies(shape, element, in_h, in_w) &&
        (selection == ConvSelection::winograd ||
         (selection == ConvSelection::automatic && winograd_pays(shape, element, h, w, amx))))
      plan.algorithm = ConvAlgorithm::winograd;
    if (i == 0 && channels % group != 0) {  // conv1: [Cout][6][KH][KW] -> [Cout][8][KH][KW] in int8, zero weights past 6
      const std::size_t cin_padded = (channels + group - 1) / group * group, taps = shape.kernel_h * shape.kernel_w;
      padded_weight.assign(shape.out_channels * cin_padded * taps, 0.0f);
      for (std::size_t n = 0; n < shape.out_channels; ++n)
        for (std::size_t ci = 0; ci < channels; ++ci)
          std::copy_n(weight + (n * channels + ci) * taps, taps, padded_weight.data() + (n * cin_padded + ci) * taps);
      shape.in_channels = cin_padded;
      weight = padded_weight.data();
    }
    st.conv = Conv2d(*kernels_, shape, weight, bias, Activation::leaky_relu, kCameraLeakySlope, plan);
    st.input = input;
    const std::size_t next_pad = last ? 0 : config_.camera_convs[i + 1].padding;
    if (last) {
      st.output = padded_tensor(buffers_, ElementType::f32, h, w, s.out_channels, 0);
    } else {
      // This output's grid, the next layer's input (the calibrated ranges; the int8 plan's, unused otherwise).
      input_q = QuantParams::from_range(config_.camera_activation_ranges[2 * i], config_.camera_activation_ranges[2 * i + 1]);
      st.output = padded_tensor(buffers_, element, h, w, s.out_channels, next_pad, input_q);
    }
    input = st.output;
    channels = s.out_channels;
    camera_stages_.push_back(std::move(st));
  }
  camera_flat_ = input.f32();
  camera_fc_ = Linear(*kernels_, config_.camera_features, h * w * channels, weights.values("camera.fc.weight").data(),
                      weights.values("camera.fc.bias").data(), Activation::relu, 0.0f, fc_element());
}

void Network::mark(const char* name, std::chrono::steady_clock::time_point& since) {
  if (!profiling_ || timing_count_ >= kMaxTimings) return;
  const auto now = std::chrono::steady_clock::now();
  timing_names_[timing_count_] = name;
  timing_ms_[timing_count_++] = std::chrono::duration<double, std::milli>(now - since).count();
  since = now;
}

std::vector<Network::LayerTiming> Network::last_timings() const {
  std::vector<LayerTiming> out;
  for (std::size_t i = 0; i < timing_count_; ++i) out.push_back({timing_names_[i], timing_ms_[i]});
  return out;
}

template <ElementType E>
void Network::write_camera_input(const Network& net, const std::uint8_t* prev, const std::uint8_t* curr,
                                 const TensorView& x) {
  const std::size_t h = net.config_.camera_height, w = net.config_.camera_width;
  if constexpr (E == ElementType::int8)
    normalise_images(prev, curr, h, w, net.camera_lut_u8_, x.u8().data, x.row_stride, net.threads_, x.channels);
  else if constexpr (E == ElementType::bf16)
    normalise_images(prev, curr, h, w, net.camera_lut_bf16_, x.bf16().data, x.row_stride, net.threads_);
  else
    normalise_images(prev, curr, h, w, net.camera_lut_, x.f32().data, x.row_stride, net.threads_);
}

void Network::run_stages(std::vector<ConvStage>& stages, std::chrono::steady_clock::time_point& since) {
  for (ConvStage& st : stages) {
    st.conv.run(st.input, st.output, threads_);
    if (st.pooled) avg_pool(*kernels_, st.pool, st.output.f32(), st.pooled_output);
    mark(st.name.c_str(), since);
  }
}

void Network::run_head(Head& head, const OrdinalBins& bins, HeadOutput& out) {
  head.fc1.run(features_.data(), head.hidden.data(), threads_);
  head.fc2.run(head.hidden.data(), head.logits.data(), threads_);
  const std::size_t n = head.logits.size();
  sigmoid(*kernels_, head.logits.data(), head.probabilities.data(), n);
  out.logits = std::span<const float>(head.logits.data(), n);
  out.probabilities = std::span<const float>(head.probabilities.data(), n);
  out.rank = hard_rank(out.logits);
  out.hard = decode_hard(bins, out.logits);
  out.soft = decode_soft(bins, out.probabilities);
  out.flat_prior = head.inverse_prior.empty() ? out.soft : decode_flat_prior(bins, out.probabilities, head.inverse_prior);
  out.spread = ordinal_spread(out.probabilities);
}

const FrameOutput& Network::run(const FrameInput& in) {
  // The calling thread's pool (every operator below takes it).
  if (threads_ > 1) WorkerPool::for_this_thread(threads_);
  std::size_t feature_offset = 0;
  timing_count_ = 0;
  auto since = std::chrono::steady_clock::now();
  if (config_.has_camera()) {
    const std::size_t h = config_.camera_height, w = config_.camera_width;
    check_image(in.image_prev, h, w, "image_prev");
    check_image(in.image_curr, h, w, "image_curr");
    camera_input_(*this, in.image_prev.data(), in.image_curr.data(), camera_stages_.front().input);
    mark("camera.input", since);
    run_stages(camera_stages_, since);
    camera_fc_.run(camera_flat_.data, features_.data(), threads_);
    mark("camera.fc", since);
    feature_offset = config_.camera_features;
  }
  if (config_.has_laser()) {
    const std::size_t length = config_.laser_length;
    check_scan(in.scan_prev, length, "scan_prev");
    check_scan(in.scan_curr, length, "scan_curr");
    const ImageView x = laser_stages_.front().input.f32();
    const float scale = config_.laser_scale;
    for (std::size_t i = 0; i < length; ++i) {
      x.data[2 * i] = in.scan_prev[i] * scale;
      x.data[2 * i + 1] = in.scan_curr[i] * scale;
    }
    mark("laser.input", since);
    run_stages(laser_stages_, since);
    laser_fc_.run(laser_flat_.data, features_.data() + feature_offset, threads_);
    mark("laser.fc", since);
  }
  run_head(rotation_, config_.rotation, output_.rotation);
  run_head(translation_, config_.translation, output_.translation);
  mark("heads", since);
  return output_;
}

std::vector<LayerInfo> Network::layers() const {
  std::vector<LayerInfo> out;
  for (const auto* stages : {&camera_stages_, &laser_stages_})
    for (const ConvStage& st : *stages) {
      Conv2dShape sh = st.conv.shape();
      if (&st == &camera_stages_.front()) sh.in_channels = config_.camera_channels;  // int8's padding adds no FLOPs
      out.push_back({st.name, 2 * st.output.height * st.output.width * sh.out_channels * sh.kernel_h * sh.kernel_w * sh.in_channels,
                     st.conv.algorithm_name(), st.conv.element(), st.conv.kernel_name(st.output.height, st.output.width)});
    }
  auto linear = [](const std::string& name, const Linear& l) {
    return LayerInfo{name, 2 * l.in_features() * l.out_features(), l.element() == ElementType::bf16 ? "bf16" : "direct",
                     l.element(), l.kernel_name()};
  };
  if (config_.has_camera()) out.push_back(linear("camera.fc", camera_fc_));
  if (config_.has_laser()) out.push_back(linear("laser.fc", laser_fc_));
  for (const auto& [name, head] : {std::pair{"head_rotation", &rotation_}, std::pair{"head_translation", &translation_}}) {
    out.push_back(linear(std::string(name) + ".fc1", head->fc1));
    out.push_back(linear(std::string(name) + ".fc2", head->fc2));
  }
  return out;
}

std::size_t Network::flops_per_frame() const {
  std::size_t total = 0;
  for (const LayerInfo& l : layers()) total += l.flops;
  return total;
}

}  // namespace fusion
