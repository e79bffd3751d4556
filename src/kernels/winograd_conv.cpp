// WinogradConv: the weight transform (and polyphase remapping) and packing at construction, and the
// threaded phases of a run (see winograd_conv.hpp). Portable code: only the element kernels'
// transforms and GEMM tile need their instruction sets.
#include "kernels/winograd_conv.hpp"

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "conv_tiles.hpp"
#include "fusion/kernels/parallel_blocks.hpp"

namespace fusion {
namespace {

constexpr std::size_t kMaxPositions = 36;  // F(4x4): 6 x 6 transformed values per tile
constexpr std::size_t kMaxBlockNr = 32;    // the widest GEMM tile a block's M buffer holds

// G (6 x 3) for F(4x4, 3x3) with the points 0, ±1, ±2, ∞: U = G g G^T.
constexpr double kG4[6][3] = {
    {1.0 / 4, 0.0, 0.0},
    {-1.0 / 6, -1.0 / 6, -1.0 / 6},
    {-1.0 / 6, 1.0 / 6, -1.0 / 6},
    {1.0 / 24, 1.0 / 12, 1.0 / 6},
    {1.0 / 24, -1.0 / 12, 1.0 / 6},
    {0.0, 0.0, 1.0},
};
// G (4 x 3) for F(2x2, 3x3) with the points 0, ±1, ∞.
constexpr double kG2[4][3] = {
    {1.0, 0.0, 0.0},
    {0.5, 0.5, 0.5},
    {0.5, -0.5, 0.5},
    {0.0, 0.0, 1.0},
};

std::string size_text(std::size_t h, std::size_t w, std::size_t c) {
  return std::to_string(h) + "x" + std::to_string(w) + "x" + std::to_string(c);
}

}  // namespace

bool WinogradConv::applies(const Conv2dShape& s, ElementType e, std::size_t height, std::size_t width) {
  if (tile_size(e) == 0 || s.in_channels % Conv2d::channel_group(e) != 0) return false;
  const bool square = s.kernel_h == s.kernel_w && s.stride_h == s.stride_w && s.pad_h == s.pad_w;
  if (!square || height == 0 || width == 0) return false;
  if (s.kernel_h == 3 && s.stride_h == 1 && s.pad_h == 1) return true;
  return s.kernel_h == 5 && s.stride_h == 2 && s.pad_h == 2 && height % 2 == 0 && width % 2 == 0;
}

std::size_t WinogradConv::tile_count(ElementType e, std::size_t out_height, std::size_t out_width) {
  const std::size_t m = tile_size(e);
  return m == 0 ? 0 : ((out_height + m - 1) / m) * ((out_width + m - 1) / m);
}

WinogradConv::WinogradConv(const ElementKernels& kernels, const Conv2dShape& shape, const float* weight,
                           const float* bias, Activation activation, float slope, std::size_t height, std::size_t width)
    : kernels_(&kernels), shape_(shape), activation_(activation), slope_(slope), height_(height), width_(width),
      tile_(tile_size(kernels.element)), positions_((tile_ + 2) * (tile_ + 2)) {
  const ElementType e = kernels.element;
  const std::string name = std::string(element_type_name(e)) + " Winograd convolution";
  if (!applies(shape, e, height, width))
    throw std::invalid_argument(name + ": needs a 3x3 kernel with stride 1 and padding 1, or 5x5 with stride 2 and "
                                "padding 2 on an even-sized input" +
                                (e == ElementType::bf16 ? ", and an even number of input channels" : "") + "; got " +
                                std::to_string(shape.in_channels) + " channels, " + std::to_string(shape.kernel_h) +
                                "x" + std::to_string(shape.kernel_w) + ", stride " + std::to_string(shape.stride_h) +
                                ", padding " + std::to_string(shape.pad_h) + " on " + std::to_string(height) + "x" +
                                std::to_string(width));
  if (shape.out_channels == 0) throw std::invalid_argument(name + ": no output channels");
  if (!kernels.winograd_input || !kernels.winograd_output)
    throw std::invalid_argument(name + ": the kernel path has no Winograd transforms of this element type");
  if (kernels.nr > kMaxBlockNr)
    throw std::invalid_argument(name + ": the kernel path's tiles are " + std::to_string(kernels.nr) +
                                " columns wide; at most " + std::to_string(kMaxBlockNr) + " expected");
  const std::size_t cin = shape.in_channels, cout = shape.out_channels, nr = kernels.nr, elem = element_size(e);
  geo_ = winograd::geometry(shape, height, width, tile_);
  panels_ = (cout + nr - 1) / nr;
  panel_bytes_ = nr * sizeof(float) + geo_.channels * nr * elem;  // a multiple of 64 for nr = 32 (16 for f32 avx2)
  packed_ = AlignedFloats(positions_ * panels_ * panel_bytes_ / sizeof(float));
  bias_ = AlignedFloats(cout);
  for (std::size_t n = 0; n < cout; ++n) bias_[n] = bias ? bias[n] : 0.0f;
  zeros_ = AlignedFloats((geo_.phases * cin * elem + sizeof(float) - 1) / sizeof(float));
  // A tile's P rows of V are contiguous; one cache line more between tiles, so that the MR rows of
  // one xi that a GEMM tile reads (a multiple of 4 KB apart otherwise) do not share an L1 set.
  tile_stride_ = positions_ * geo_.channels + 64 / elem;
  v_ = AlignedFloats((geo_.tiles * tile_stride_ * elem + sizeof(float) - 1) / sizeof(float));

  // U[xi] as the [Cout][C] weight of a 1x1 convolution, packed with zero bias, then stored
  // panel-major ([panel][xi]): a block of the run reads its P panels as one contiguous run, and the
  // blocks of a run read U front to back.
  const std::vector<float> u_all = tile_ == 4 ? winograd::transformed_weights(shape, weight, geo_, kG4)
                                              : winograd::transformed_weights(shape, weight, geo_, kG2);  // [P][Cout][C]
  const Conv2dShape one_by_one{geo_.channels, cout, 1, 1, 1, 1, 0, 0};
  auto* base = reinterpret_cast<unsigned char*>(packed_.data());
  AlignedFloats one_position(panels_ * panel_bytes_ / sizeof(float));
  auto* position_bytes = reinterpret_cast<unsigned char*>(one_position.data());
  for (std::size_t xi = 0; xi < positions_; ++xi) {
    const float* u = u_all.data() + xi * cout * geo_.channels;
    if (e == ElementType::bf16)
      conv_tiles::pack_panels<std::uint16_t>(one_by_one, nr, u, nullptr, position_bytes, float_to_bf16);
    else
      conv_tiles::pack_panels<float>(one_by_one, nr, u, nullptr, position_bytes, [](float v) { return v; });
    for (std::size_t nt = 0; nt < panels_; ++nt)
      std::memcpy(base + (nt * positions_ + xi) * panel_bytes_, position_bytes + nt * panel_bytes_, panel_bytes_);
  }
}

void WinogradConv::run(const TensorView& input, const TensorView& output, int threads) const {
  if (input.height != height_ || input.width != width_ || input.channels != shape_.in_channels ||
      output.height != geo_.out_h || output.width != geo_.out_w || output.channels != shape_.out_channels)
    throw std::invalid_argument("WinogradConv: run on " + size_text(input.height, input.width, input.channels) + " -> " +
                                size_text(output.height, output.width, output.channels) + "; planned for " +
                                size_text(height_, width_, shape_.in_channels) + " -> " +
                                size_text(geo_.out_h, geo_.out_w, shape_.out_channels));
  transform_input(input, threads);
  multiply_and_transform_output(output, threads);
}

void WinogradConv::transform_input(const TensorView& input, int threads) const {
  // One call per polyphase row dy: the virtual pixel's channels (dy, 0..1, ci) are the 2 Cin (or
  // Cin) contiguous values from input pixel (phases * y + dy, phases * x).
  const std::size_t elem = element_size(kernels_->element);
  const std::size_t run = geo_.phases * shape_.in_channels;
  auto* v = reinterpret_cast<unsigned char*>(v_.data());  // mutable scratch
  const auto* in = static_cast<const unsigned char*>(input.data);
  const std::size_t row_bytes = input.row_stride * elem, pixel_bytes = shape_.in_channels * elem;
  const WinogradInputFn transform = kernels_->winograd_input.fn;
  parallel_blocks(threads, geo_.tiles, [&](std::size_t begin, std::size_t end) {
    const void* patch[kMaxPositions];
    for (std::size_t t = begin; t < end; ++t) {
      for (std::size_t dy = 0; dy < geo_.phases; ++dy) {
        winograd::tile_patch(geo_, tile_, t, dy, in, row_bytes, pixel_bytes, zeros_.data(), patch);
        transform(WinogradInputArgs{patch, run, v + (t * tile_stride_ + dy * run) * elem, geo_.channels});
      }
    }
  });
}

void WinogradConv::multiply_and_transform_output(const TensorView& output, int threads) const {
  const ElementKernels& k = *kernels_;
  const ConvVariant& variant = conv_variant_for(k, geo_.tiles);
  const std::size_t cin = geo_.channels, cout = shape_.out_channels, mr = variant.mr, nr = k.nr;
  const std::size_t m_tiles = (geo_.tiles + mr - 1) / mr, positions = positions_, tile = tile_;
  const std::size_t elem = element_size(k.element), out_elem = element_size(output.element);
  const auto* v = reinterpret_cast<const unsigned char*>(v_.data());
  const auto* panels = reinterpret_cast<const unsigned char*>(packed_.data());
  auto* base = static_cast<unsigned char*>(output.data);
  const WinogradOutputFn transform = k.winograd_output.fn;
  // Blocks ordered (panel, M tile): consecutive blocks share the P positions' panel of U (in L2),
  // and each block's M stays in cache.
  const std::size_t u_bytes = positions * cin * cout * elem;
  const PartedBlocks order{m_tiles, panels_, region_parts(threads, u_bytes, kRegionFirstMaxWinogradWeightBytes)};
  parallel_blocks(threads, panels_ * m_tiles, [&](std::size_t begin, std::size_t end) {
    alignas(64) float m_block[kMaxPositions * kMaxMr * kMaxBlockNr];  // [P][MR][NR] fp32: this block's M
    const void* a_rows[kMaxMr];
    void* c_rows[kMaxMr];
    void* pixels[16];  // the m x m output tile, m <= 4
    for (std::size_t b = begin; b < end; ++b) {
      std::size_t nt, mt;
      order.block(b, nt, mt);
      const std::size_t t0 = mt * mr, n0 = nt * nr;
      const std::size_t m_valid = geo_.tiles - t0 < mr ? geo_.tiles - t0 : mr;
      const std::size_t n_valid = cout - n0 < nr ? cout - n0 : nr;
      for (std::size_t xi = 0; xi < positions; ++xi) {
        for (std::size_t i = 0; i < mr; ++i) {
          const std::size_t t = t0 + (i < m_valid ? i : m_valid - 1);
          a_rows[i] = v + (t * tile_stride_ + xi * cin) * elem;
          c_rows[i] = m_block + (xi * mr + i) * nr;
        }
        variant.tile(ConvTileArgs{a_rows, 1, cin, cin, panels + (nt * positions + xi) * panel_bytes_, nullptr, c_rows,
                                  ElementType::f32, 1.0f, 0.0f, m_valid, n_valid, Activation::none, 0.0f});
      }
      // Y = A^T M A + bias for the block's tiles and channels [n0, n0 + n_valid).
      for (std::size_t i = 0; i < m_valid; ++i) {
        const std::size_t t = t0 + i;
        const std::size_t y0 = (t / geo_.tiles_w) * tile, x0 = (t % geo_.tiles_w) * tile;
        for (std::size_t r = 0; r < tile; ++r)
          for (std::size_t c = 0; c < tile; ++c)
            pixels[r * tile + c] = (y0 + r < geo_.out_h && x0 + c < geo_.out_w)
                                       ? base + ((y0 + r) * output.row_stride + (x0 + c) * cout + n0) * out_elem
                                       : nullptr;
        transform(WinogradOutputArgs{m_block + i * nr, mr * nr, bias_.data() + n0, pixels, output.element, n_valid,
                                     activation_, slope_});
      }
    }
  });
}

}  // namespace fusion
