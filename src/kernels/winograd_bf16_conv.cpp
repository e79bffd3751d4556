// WinogradBf16Conv: the weight transform (and polyphase remapping) and bf16 packing at
// construction, and the three threaded phases of a run (see winograd_bf16_conv.hpp). Portable code:
// only the table's transforms and GEMM tile need AVX512_BF16.
#include "kernels/winograd_bf16_conv.hpp"

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "conv_tiles.hpp"
#include "fusion/kernels/parallel_blocks.hpp"
#include "kernels/winograd_conv.hpp"
#include "winograd_common.hpp"

namespace fusion {
namespace {

constexpr std::size_t kPositions = 16;  // 4 x 4 transformed values per tile
constexpr std::size_t kMaxBlockNr = 32;  // the widest GEMM tile a block's M buffer holds (the table's nr)

// G (4 x 3) for F(2x2, 3x3) with the points 0, ±1, ∞: U = G g G^T.
constexpr double kG[4][3] = {
    {1.0, 0.0, 0.0},
    {0.5, 0.5, 0.5},
    {0.5, -0.5, 0.5},
    {0.0, 0.0, 1.0},
};

std::size_t floats_for_bf16(std::size_t n) { return (n + 1) / 2; }

}  // namespace

bool WinogradBf16Conv::applies(const Conv2dShape& shape, std::size_t height, std::size_t width) {
  return WinogradConv::applies(shape, height, width) && shape.in_channels % 2 == 0;
}

std::size_t WinogradBf16Conv::tile_count(std::size_t out_height, std::size_t out_width) {
  return ((out_height + kTile - 1) / kTile) * ((out_width + kTile - 1) / kTile);
}

WinogradBf16Conv::WinogradBf16Conv(const Bf16KernelTable& kernels, const Conv2dShape& shape, const float* weight,
                                   const float* bias, Activation activation, float slope, std::size_t height,
                                   std::size_t width)
    : kernels_(&kernels), shape_(shape), activation_(activation), slope_(slope), height_(height), width_(width) {
  if (!applies(shape, height, width))
    throw std::invalid_argument("WinogradBf16Conv: needs an even number of input channels and a 3x3 kernel with stride 1 "
                                "and padding 1, or 5x5 with stride 2 and padding 2 on an even-sized input; got " +
                                std::to_string(shape.in_channels) + " channels, " + std::to_string(shape.kernel_h) + "x" +
                                std::to_string(shape.kernel_w) + ", stride " + std::to_string(shape.stride_h) +
                                ", padding " + std::to_string(shape.pad_h) + " on " + std::to_string(height) + "x" +
                                std::to_string(width));
  if (shape.out_channels == 0) throw std::invalid_argument("WinogradBf16Conv: no output channels");
  if (kernels.nr > kMaxBlockNr)
    throw std::invalid_argument("WinogradBf16Conv: the kernel table's tiles are " + std::to_string(kernels.nr) +
                                " columns wide; at most " + std::to_string(kMaxBlockNr) + " expected");
  const std::size_t cin = shape.in_channels, cout = shape.out_channels, nr = kernels.nr;
  geo_ = winograd::geometry(shape, height, width, kTile);
  const winograd::Geometry& g = geo_;
  panels_ = (cout + nr - 1) / nr;
  panel_bytes_ = conv_tiles::panel_bytes<std::uint16_t>(nr, geo_.channels);  // a multiple of 64 for nr = 32
  packed_ = AlignedFloats(kPositions * panels_ * panel_bytes_ / sizeof(float));
  bias_ = AlignedFloats(cout);
  for (std::size_t n = 0; n < cout; ++n) bias_[n] = bias ? bias[n] : 0.0f;
  zeros_ = AlignedFloats(floats_for_bf16(geo_.phases * cin));
  // A tile's 16 rows of V are contiguous; one cache line more between tiles, so that the MR rows of
  // one xi that a GEMM tile reads (a multiple of 4 KB apart otherwise) do not share an L1 set.
  tile_stride_ = kPositions * geo_.channels + 32;
  v_ = AlignedFloats(floats_for_bf16(geo_.tiles * tile_stride_));

  // U[xi] as the [Cout][C] weight of a 1x1 convolution, packed in bf16 with zero bias.
  const std::vector<float> u_all = winograd::transformed_weights(shape, weight, g, kG);  // [16][Cout][C]
  const Conv2dShape one_by_one{geo_.channels, cout, 1, 1, 1, 1, 0, 0};
  // Packed per xi, then stored panel-major ([panel][xi]): a block of the run reads its 16 panels as
  // one contiguous run, and the blocks of a run read U front to back.
  auto* base = reinterpret_cast<unsigned char*>(packed_.data());
  AlignedFloats one_position(panels_ * panel_bytes_ / sizeof(float));
  const auto* position_bytes = reinterpret_cast<const unsigned char*>(one_position.data());
  for (std::size_t xi = 0; xi < kPositions; ++xi) {
    conv_tiles::pack_panels<std::uint16_t>(one_by_one, nr, u_all.data() + xi * cout * geo_.channels, nullptr,
                                           reinterpret_cast<unsigned char*>(one_position.data()), float_to_bf16);
    for (std::size_t nt = 0; nt < panels_; ++nt)
      std::memcpy(base + (nt * kPositions + xi) * panel_bytes_, position_bytes + nt * panel_bytes_, panel_bytes_);
  }
}

void WinogradBf16Conv::check_sizes(const Bf16ImageView& input, std::size_t out_h, std::size_t out_w,
                                   std::size_t out_c) const {
  if (input.height != height_ || input.width != width_ || input.channels != shape_.in_channels || out_h != geo_.out_h ||
      out_w != geo_.out_w || out_c != shape_.out_channels)
    throw std::invalid_argument("WinogradBf16Conv: run on " + std::to_string(input.height) + "x" +
                                std::to_string(input.width) + "x" + std::to_string(input.channels) + " -> " +
                                std::to_string(out_h) + "x" + std::to_string(out_w) + "x" + std::to_string(out_c) +
                                "; planned for " + std::to_string(height_) + "x" + std::to_string(width_) + "x" +
                                std::to_string(shape_.in_channels) + " -> " + std::to_string(geo_.out_h) + "x" +
                                std::to_string(geo_.out_w) + "x" + std::to_string(shape_.out_channels));
}

void WinogradBf16Conv::run(const Bf16ImageView& input, const Bf16ImageView& output, int threads) const {
  check_sizes(input, output.height, output.width, output.channels);
  transform_input(input, threads);
  multiply_and_transform_output(output.data, output.row_stride, true, threads);
}

void WinogradBf16Conv::run(const Bf16ImageView& input, const ImageView& output, int threads) const {
  check_sizes(input, output.height, output.width, output.channels);
  transform_input(input, threads);
  multiply_and_transform_output(output.data, output.row_stride, false, threads);
}

void WinogradBf16Conv::transform_input(const Bf16ImageView& input, int threads) const {
  // One call per polyphase row dy: the virtual pixel's channels (dy, 0..1, ci) are the 2 Cin (or
  // Cin) contiguous values from input pixel (phases * y + dy, phases * x).
  const std::size_t run = geo_.phases * shape_.in_channels, cin = shape_.in_channels;
  auto* v = reinterpret_cast<std::uint16_t*>(v_.data());  // mutable scratch
  const auto* zeros = reinterpret_cast<const std::uint16_t*>(zeros_.data());
  const winograd::Geometry& g = geo_;
  parallel_blocks(threads, geo_.tiles, [&](std::size_t begin, std::size_t end) {
    const std::uint16_t* patch[kPositions];
    for (std::size_t t = begin; t < end; ++t) {
      for (std::size_t dy = 0; dy < geo_.phases; ++dy) {
        winograd::tile_patch<4>(g, kTile, t, dy, static_cast<const std::uint16_t*>(input.data), input.row_stride, cin,
                                zeros, patch);
        kernels_->winograd_input(Bf16WinogradInputArgs{patch, run, v + t * tile_stride_ + dy * run, geo_.channels});
      }
    }
  });
}

void WinogradBf16Conv::multiply_and_transform_output(void* out, std::size_t row_stride, bool output_bf16,
                                                     int threads) const {
  const Bf16KernelTable& kt = *kernels_;
  const Bf16KernelTable::Variant& variant = least_waste_variant(kt.conv, kt.conv_count, geo_.tiles);
  const std::size_t cin = geo_.channels, cout = shape_.out_channels, mr = variant.mr, nr = kt.nr;
  const std::size_t m_tiles = (geo_.tiles + mr - 1) / mr;
  const std::size_t elem = output_bf16 ? sizeof(std::uint16_t) : sizeof(float);
  const auto* v = reinterpret_cast<const std::uint16_t*>(v_.data());
  const auto* panels = reinterpret_cast<const unsigned char*>(packed_.data());
  auto* base = static_cast<unsigned char*>(out);
  // Blocks ordered (panel, M tile): consecutive blocks share the 16 positions' panel of U (in L2),
  // and each block's M never leaves L1.
  const std::size_t u_bytes = kPositions * cin * cout * sizeof(std::uint16_t);
  const PartedBlocks order{m_tiles, panels_, region_parts(threads, u_bytes, kRegionFirstMaxWinogradWeightBytes)};
  parallel_blocks(threads, panels_ * m_tiles, [&](std::size_t begin, std::size_t end) {
    alignas(64) float m_block[kPositions * kMaxMr * kMaxBlockNr];  // [16][MR][NR] fp32: this block's M
    const std::uint16_t* a_rows[kMaxMr];
    void* c_rows[kMaxMr];
    void* pixels[kTile * kTile];
    for (std::size_t b = begin; b < end; ++b) {
      std::size_t nt, mt;
      order.block(b, nt, mt);
      const std::size_t t0 = mt * mr, n0 = nt * nr;
      const std::size_t m_valid = geo_.tiles - t0 < mr ? geo_.tiles - t0 : mr;
      const std::size_t n_valid = cout - n0 < nr ? cout - n0 : nr;
      for (std::size_t xi = 0; xi < kPositions; ++xi) {
        for (std::size_t i = 0; i < mr; ++i) {
          const std::size_t t = t0 + (i < m_valid ? i : m_valid - 1);
          a_rows[i] = v + t * tile_stride_ + xi * cin;
          c_rows[i] = m_block + (xi * mr + i) * nr;
        }
        variant.tile(Bf16ConvTileArgs{a_rows, 1, cin, cin, panels + (nt * kPositions + xi) * panel_bytes_, c_rows, false,
                                      m_valid, n_valid, Activation::none, 0.0f});
      }
      // Y = A^T M A + bias for the block's tiles and channels [n0, n0 + n_valid).
      for (std::size_t i = 0; i < m_valid; ++i) {
        const std::size_t t = t0 + i;
        const std::size_t y0 = (t / geo_.tiles_w) * kTile, x0 = (t % geo_.tiles_w) * kTile;
        for (std::size_t r = 0; r < kTile; ++r)
          for (std::size_t c = 0; c < kTile; ++c)
            pixels[r * kTile + c] = (y0 + r < geo_.out_h && x0 + c < geo_.out_w)
                                        ? base + ((y0 + r) * row_stride + (x0 + c) * cout + n0) * elem
                                        : nullptr;
        kernels_->winograd_output(Bf16WinogradOutputArgs{m_block + i * nr, mr * nr, bias_.data() + n0, pixels,
                                                         output_bf16, n_valid, activation_, slope_});
      }
    }
  });
}

}  // namespace fusion
