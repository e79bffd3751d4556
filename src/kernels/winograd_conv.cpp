// WinogradConv: the weight transform (and polyphase remapping) and packing at construction, and the
// three threaded phases of a run (see winograd_conv.hpp).
#include "kernels/winograd_conv.hpp"

#include <stdexcept>
#include <string>
#include <vector>

#include "conv_tiles.hpp"
#include "fusion/kernels/parallel_blocks.hpp"
#include "winograd_common.hpp"

namespace fusion {
namespace {

constexpr std::size_t kPositions = 36;  // 6 x 6 transformed values per tile

// G (6 x 3) for F(4x4, 3x3) with the points 0, ±1, ±2, ∞: U = G g G^T.
constexpr double kG[6][3] = {
    {1.0 / 4, 0.0, 0.0},
    {-1.0 / 6, -1.0 / 6, -1.0 / 6},
    {-1.0 / 6, 1.0 / 6, -1.0 / 6},
    {1.0 / 24, 1.0 / 12, 1.0 / 6},
    {1.0 / 24, -1.0 / 12, 1.0 / 6},
    {0.0, 0.0, 1.0},
};

}  // namespace

bool WinogradConv::applies(const Conv2dShape& s, std::size_t height, std::size_t width) {
  const bool square = s.kernel_h == s.kernel_w && s.stride_h == s.stride_w && s.pad_h == s.pad_w;
  if (!square || height == 0 || width == 0) return false;
  if (s.kernel_h == 3 && s.stride_h == 1 && s.pad_h == 1) return true;
  return s.kernel_h == 5 && s.stride_h == 2 && s.pad_h == 2 && height % 2 == 0 && width % 2 == 0;
}

std::size_t WinogradConv::tile_count(std::size_t out_height, std::size_t out_width) {
  return ((out_height + kTile - 1) / kTile) * ((out_width + kTile - 1) / kTile);
}

WinogradConv::WinogradConv(const KernelTable& kernels, const Conv2dShape& shape, const float* weight, const float* bias,
                           Activation activation, float slope, std::size_t height, std::size_t width)
    : kernels_(&kernels), shape_(shape), activation_(activation), slope_(slope), height_(height), width_(width) {
  if (!applies(shape, height, width))
    throw std::invalid_argument("WinogradConv: needs a 3x3 kernel with stride 1 and padding 1, or 5x5 with stride 2 and "
                                "padding 2 on an even-sized input; got " + std::to_string(shape.kernel_h) + "x" +
                                std::to_string(shape.kernel_w) + ", stride " + std::to_string(shape.stride_h) + "x" +
                                std::to_string(shape.stride_w) + ", padding " + std::to_string(shape.pad_h) + "x" +
                                std::to_string(shape.pad_w) + " on " + std::to_string(height) + "x" + std::to_string(width));
  if (shape.in_channels == 0 || shape.out_channels == 0) throw std::invalid_argument("WinogradConv: no channels");
  const std::size_t cin = shape.in_channels, cout = shape.out_channels, nr = kernels.nr;
  geo_ = winograd::geometry(shape, height, width, kTile);
  const winograd::Geometry& g = geo_;
  panels_ = (cout + nr - 1) / nr;
  panel_floats_ = conv_tiles::panel_bytes<float>(nr, geo_.channels) / sizeof(float);  // NR + C * NR
  packed_ = AlignedFloats(kPositions * panels_ * panel_floats_);
  bias_ = AlignedFloats(cout);
  for (std::size_t n = 0; n < cout; ++n) bias_[n] = bias ? bias[n] : 0.0f;
  zeros_ = AlignedFloats(geo_.phases * cin);
  v_ = AlignedFloats(kPositions * geo_.tiles * geo_.channels);
  m_ = AlignedFloats(kPositions * geo_.tiles * cout);

  // U[xi] as the [Cout][C] weight of a 1x1 convolution, packed by the Conv2d routine (zero bias:
  // the bias is added after the output transform).
  const std::vector<float> u_all = winograd::transformed_weights(shape, weight, g, kG);  // [36][Cout][C]
  const Conv2dShape one_by_one{geo_.channels, cout, 1, 1, 1, 1, 0, 0};
  for (std::size_t xi = 0; xi < kPositions; ++xi)
    conv_tiles::pack_panels<float>(one_by_one, nr, u_all.data() + xi * cout * geo_.channels, nullptr,
                                   reinterpret_cast<unsigned char*>(packed_.data() + xi * panels_ * panel_floats_),
                                   [](float v) { return v; });
}

void WinogradConv::run(const ImageView& input, const ImageView& output, int threads) const {
  if (input.height != height_ || input.width != width_ || output.height != geo_.out_h || output.width != geo_.out_w ||
      input.channels != shape_.in_channels || output.channels != shape_.out_channels)
    throw std::invalid_argument("WinogradConv: run on " + std::to_string(input.height) + "x" + std::to_string(input.width) +
                                "x" + std::to_string(input.channels) + " -> " + std::to_string(output.height) + "x" +
                                std::to_string(output.width) + "x" + std::to_string(output.channels) +
                                "; planned for " + std::to_string(height_) + "x" + std::to_string(width_) + "x" +
                                std::to_string(shape_.in_channels) + " -> " + std::to_string(geo_.out_h) + "x" +
                                std::to_string(geo_.out_w) + "x" + std::to_string(shape_.out_channels));
  transform_input(input, threads);
  multiply(threads);
  transform_output(output, threads);
}

void WinogradConv::transform_input(const ImageView& input, int threads) const {
  // One call per polyphase row dy: the virtual pixel's channels (dy, 0..1, ci) are the 2 Cin (or
  // Cin) contiguous floats from input pixel (phases * y + dy, phases * x).
  const std::size_t run = geo_.phases * shape_.in_channels;
  float* v = v_.data();  // mutable scratch
  const winograd::Geometry& g = geo_;
  parallel_blocks(threads, geo_.tiles, [&](std::size_t begin, std::size_t end) {
    const float* patch[kPositions];
    for (std::size_t t = begin; t < end; ++t) {
      for (std::size_t dy = 0; dy < geo_.phases; ++dy) {
        winograd::tile_patch<6>(g, kTile, t, dy, static_cast<const float*>(input.data), input.row_stride,
                                shape_.in_channels, zeros_.data(), patch);
        kernels_->winograd.input(WinogradInputArgs{patch, run, v + t * geo_.channels + dy * run, geo_.tiles * geo_.channels});
      }
    }
  });
}

void WinogradConv::multiply(int threads) const {
  const KernelTable& kt = *kernels_;
  const ConvVariant& variant = conv_variant_for(kt, geo_.tiles);
  const std::size_t cin = geo_.channels, cout = shape_.out_channels, mr = variant.mr, nr = kt.nr;
  const std::size_t m_tiles = (geo_.tiles + mr - 1) / mr;
  const std::size_t per_position = panels_ * m_tiles;
  const float* v = v_.data();
  float* m = m_.data();  // mutable scratch
  // Blocks ordered (xi, panel, M tile): consecutive blocks share one panel of U.
  parallel_blocks(threads, kPositions * per_position, [&](std::size_t begin, std::size_t end) {
    const float* a_rows[kMaxMr];
    float* c_rows[kMaxMr];
    for (std::size_t b = begin; b < end; ++b) {
      const std::size_t xi = b / per_position, nt = (b % per_position) / m_tiles, mt = b % m_tiles;
      const std::size_t t0 = mt * mr, n0 = nt * nr;
      const std::size_t m_valid = geo_.tiles - t0 < mr ? geo_.tiles - t0 : mr;
      const std::size_t n_valid = cout - n0 < nr ? cout - n0 : nr;
      for (std::size_t i = 0; i < mr; ++i) {
        const std::size_t t = t0 + (i < m_valid ? i : m_valid - 1);
        a_rows[i] = v + (xi * geo_.tiles + t) * cin;
        c_rows[i] = m + (xi * geo_.tiles + t) * cout + n0;
      }
      variant.tile(ConvTileArgs{a_rows, 1, cin, 0, packed_.data() + (xi * panels_ + nt) * panel_floats_, c_rows,
                                m_valid, n_valid, Activation::none, 0.0f});
    }
  });
}

void WinogradConv::transform_output(const ImageView& output, int threads) const {
  const std::size_t cout = shape_.out_channels;
  const float* m = m_.data();
  parallel_blocks(threads, geo_.tiles, [&](std::size_t begin, std::size_t end) {
    float* out[kTile * kTile];
    for (std::size_t t = begin; t < end; ++t) {
      const std::size_t y0 = (t / geo_.tiles_w) * kTile, x0 = (t % geo_.tiles_w) * kTile;
      for (std::size_t r = 0; r < kTile; ++r)
        for (std::size_t c = 0; c < kTile; ++c)
          out[r * kTile + c] = (y0 + r < geo_.out_h && x0 + c < geo_.out_w) ? output.pixel(y0 + r, x0 + c) : nullptr;
      kernels_->winograd.output(
          WinogradOutputArgs{m + t * cout, geo_.tiles * cout, bias_.data(), out, cout, activation_, slope_});
    }
  });
}

}  // namespace fusion
