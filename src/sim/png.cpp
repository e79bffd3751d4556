// PNG through OpenCV imgcodecs (include/fusion/sim/png.hpp). OpenCV stores BGR; we swap here.
#include "fusion/sim/png.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

namespace fusion::sim {

std::vector<std::uint8_t> encode_png_rgb(const std::uint8_t* rgb, int width, int height, int level) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("encode_png_rgb: empty image");
  cv::Mat bgr(height, width, CV_8UC3);
  for (int v = 0; v < height; ++v) {
    const std::uint8_t* src = rgb + std::size_t(v) * std::size_t(width) * 3;
    std::uint8_t* dst = bgr.ptr<std::uint8_t>(v);
    for (int u = 0; u < width; ++u) {
      dst[3 * u + 0] = src[3 * u + 2];
      dst[3 * u + 1] = src[3 * u + 1];
      dst[3 * u + 2] = src[3 * u + 0];
    }
  }
  std::vector<std::uint8_t> out;
  const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, level, cv::IMWRITE_PNG_STRATEGY,
                                   cv::IMWRITE_PNG_STRATEGY_DEFAULT};
  if (!cv::imencode(".png", bgr, out, params)) throw std::runtime_error("PNG encoding failed");
  return out;
}

RgbImage read_png_rgb(const std::string& path) {
  const cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
  if (bgr.empty()) throw std::runtime_error(path + ": cannot read as an image");
  RgbImage img;
  img.width = bgr.cols;
  img.height = bgr.rows;
  img.rgb.resize(std::size_t(img.width) * std::size_t(img.height) * 3);
  for (int v = 0; v < img.height; ++v) {
    const std::uint8_t* src = bgr.ptr<std::uint8_t>(v);
    std::uint8_t* dst = img.rgb.data() + std::size_t(v) * std::size_t(img.width) * 3;
    for (int u = 0; u < img.width; ++u) {
      dst[3 * u + 0] = src[3 * u + 2];
      dst[3 * u + 1] = src[3 * u + 1];
      dst[3 * u + 2] = src[3 * u + 0];
    }
  }
  return img;
}

}  // namespace fusion::sim
