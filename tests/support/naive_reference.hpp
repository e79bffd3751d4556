// Naive double-precision references for every kernel, written from the definitions (PyTorch
// semantics), with no tiling, packing or vectorisation. Activations are channels-innermost.
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

#include "kernels/kernel_table.hpp"

namespace fusion::test {

inline double activate(double x, Activation act, double slope) {
  if (act == Activation::relu) return x > 0 ? x : 0;
  if (act == Activation::leaky_relu) return x < 0 ? slope * x : x;
  return x;
}

// input [H][W][Cin] (dense), weight [Cout][Cin][KH][KW], bias [Cout] -> [Ho][Wo][Cout].
// `magnitude` (optional) receives sum |w x| + |b| per output, for error bounds.
inline std::vector<double> conv2d_reference(const std::vector<float>& input, std::size_t h, std::size_t w, std::size_t cin,
                                            const std::vector<float>& weight, const std::vector<float>& bias,
                                            std::size_t cout, std::size_t kh, std::size_t kw, std::size_t sh,
                                            std::size_t sw, std::size_t ph, std::size_t pw, Activation act, double slope,
                                            std::size_t& ho, std::size_t& wo, std::vector<double>* magnitude = nullptr) {
  ho = (h + 2 * ph - kh) / sh + 1;
  wo = (w + 2 * pw - kw) / sw + 1;
  std::vector<double> out(ho * wo * cout);
  if (magnitude) magnitude->assign(out.size(), 0.0);
  for (std::size_t oy = 0; oy < ho; ++oy)
    for (std::size_t ox = 0; ox < wo; ++ox)
      for (std::size_t n = 0; n < cout; ++n) {
        double s = bias.empty() ? 0.0 : bias[n];
        double mag = std::fabs(s);
        for (std::size_t ci = 0; ci < cin; ++ci)
          for (std::size_t r = 0; r < kh; ++r)
            for (std::size_t q = 0; q < kw; ++q) {
              const long iy = long(oy * sh + r) - long(ph), ix = long(ox * sw + q) - long(pw);
              if (iy < 0 || ix < 0 || iy >= long(h) || ix >= long(w)) continue;
              const double term = double(weight[((n * cin + ci) * kh + r) * kw + q]) *
                                  double(input[(std::size_t(iy) * w + std::size_t(ix)) * cin + ci]);
              s += term;
              mag += std::fabs(term);
            }
        const std::size_t o = (oy * wo + ox) * cout + n;
        out[o] = activate(s, act, slope);
        if (magnitude) (*magnitude)[o] = mag;
      }
  return out;
}

// y = act(W x + b), W [out][in].
inline std::vector<double> linear_reference(const std::vector<float>& weight, const std::vector<float>& x,
                                            const std::vector<float>& bias, std::size_t out, Activation act,
                                            double slope = 0.0) {
  const std::size_t in = x.size();
  std::vector<double> y(out);
  for (std::size_t r = 0; r < out; ++r) {
    double s = bias.empty() ? 0.0 : bias[r];
    for (std::size_t k = 0; k < in; ++k) s += double(weight[r * in + k]) * double(x[k]);
    y[r] = activate(s, act, slope);
  }
  return y;
}

// Average pooling, no padding, floor sizes: [H][W][C] -> [Ho][Wo][C].
inline std::vector<double> avg_pool_reference(const std::vector<float>& input, std::size_t h, std::size_t w,
                                              std::size_t c, std::size_t kh, std::size_t kw, std::size_t sh,
                                              std::size_t sw, std::size_t& ho, std::size_t& wo) {
  ho = (h - kh) / sh + 1;
  wo = (w - kw) / sw + 1;
  std::vector<double> out(ho * wo * c);
  for (std::size_t oy = 0; oy < ho; ++oy)
    for (std::size_t ox = 0; ox < wo; ++ox)
      for (std::size_t ch = 0; ch < c; ++ch) {
        double s = 0;
        for (std::size_t r = 0; r < kh; ++r)
          for (std::size_t q = 0; q < kw; ++q) s += input[((oy * sh + r) * w + ox * sw + q) * c + ch];
        out[(oy * wo + ox) * c + ch] = s / double(kh * kw);
      }
  return out;
}

inline double sigmoid_reference(double x) { return 1.0 / (1.0 + std::exp(-x)); }

}  // namespace fusion::test
