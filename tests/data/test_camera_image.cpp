// Camera pre-processing (docs/spec.md §4): the area resize against a naive 2D-overlap reference, exact on
// identity and integer ratios; PNG decoding of 8-bit BGR / BGRA / grey and 16-bit images to RGB;
// errors for files that are not PNGs, truncated or absurdly large ones. With FUSION_KITTI_SAMPLES,
// also the real KITTI image.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>

#include "data/data_test_support.hpp"
#include "fusion/data/data_error.hpp"
#include "fusion/data/camera_image.hpp"

using namespace fusion;
using fusion::test::TempDir;

namespace {

RgbImage random_image(std::size_t w, std::size_t h, std::uint32_t seed) {
  std::mt19937 rng(seed);
  RgbImage img;
  img.width = w;
  img.height = h;
  img.pixels.resize(w * h * 3);
  for (auto& p : img.pixels) p = static_cast<std::uint8_t>(rng() & 255);
  return img;
}

// Naive reference: output pixel (ox, oy) = sum over the source pixels its footprint
// [ox W/w, (ox+1) W/w) x [oy H/h, (oy+1) H/h) overlaps of value x overlap area, / footprint area.
std::vector<long double> naive_area_resize(const RgbImage& src, std::size_t w, std::size_t h) {
  std::vector<long double> out(w * h * 3, 0.0L);
  const long double W = src.width, H = src.height;
  for (std::size_t oy = 0; oy < h; ++oy)
    for (std::size_t ox = 0; ox < w; ++ox) {
      const long double x0 = ox * W / w, x1 = (ox + 1) * W / w, y0 = oy * H / h, y1 = (oy + 1) * H / h;
      long double acc[3] = {0, 0, 0};
      for (std::size_t sy = static_cast<std::size_t>(std::floor(y0)); sy < src.height && sy < y1; ++sy)
        for (std::size_t sx = static_cast<std::size_t>(std::floor(x0)); sx < src.width && sx < x1; ++sx) {
          const long double ax = std::min<long double>(x1, sx + 1) - std::max<long double>(x0, sx);
          const long double ay = std::min<long double>(y1, sy + 1) - std::max<long double>(y0, sy);
          if (ax <= 0 || ay <= 0) continue;
          for (int c = 0; c < 3; ++c) acc[c] += ax * ay * src.pixels[(sy * src.width + sx) * 3 + c];
        }
      for (int c = 0; c < 3; ++c) out[(oy * w + ox) * 3 + c] = acc[c] / ((x1 - x0) * (y1 - y0));
    }
  return out;
}

}  // namespace

TEST_CASE("data/camera: area resize matches the naive 2D-overlap reference") {
  const std::size_t cases[][4] = {{1241, 376, 416, 128}, {1242, 375, 416, 128}, {37, 23, 5, 7},
                                  {10, 10, 3, 3},        {3, 2, 7, 5},          {1, 1, 4, 2}};
  for (const auto& c : cases) {
    CAPTURE(c[0]);
    CAPTURE(c[1]);
    CAPTURE(c[2]);
    CAPTURE(c[3]);
    const RgbImage src = random_image(c[0], c[1], static_cast<std::uint32_t>(c[0] * 31 + c[1]));
    const std::vector<double> got = area_resize_exact(src, c[2], c[3]);
    const std::vector<long double> want = naive_area_resize(src, c[2], c[3]);
    REQUIRE(got.size() == want.size());
    double worst = 0;
    for (std::size_t i = 0; i < got.size(); ++i) worst = std::max(worst, double(std::fabs(got[i] - want[i])));
    CHECK(worst < 1e-9);
    const RgbImage r = area_resize(src, c[2], c[3]);
    CHECK(r.width == c[2]);
    CHECK(r.height == c[3]);
    std::size_t off = 0;
    for (std::size_t i = 0; i < got.size(); ++i) {
      const long double rounded = std::floor(want[i] + 0.5L);
      if (r.pixels[i] != rounded && std::fabs(std::fabs(want[i] - std::floor(want[i])) - 0.5L) > 1e-9L) ++off;
    }
    CHECK(off == 0);  // rounded half up, except possibly at exact ties
  }
}

TEST_CASE("data/camera: area resize is exact on identity and integer ratios") {
  const RgbImage src = random_image(416, 128, 5);
  CHECK(area_resize(src).pixels == src.pixels);

  for (std::size_t k : {2u, 3u, 4u}) {
    CAPTURE(k);
    const RgbImage big = random_image(416 * k, 128 * k, static_cast<std::uint32_t>(k));
    const RgbImage r = area_resize(big);
    REQUIRE(r.pixels.size() == 416 * 128 * 3);
    std::size_t wrong = 0;
    for (std::size_t oy = 0; oy < 128; ++oy)
      for (std::size_t ox = 0; ox < 416; ++ox)
        for (std::size_t c = 0; c < 3; ++c) {
          unsigned sum = 0;
          for (std::size_t dy = 0; dy < k; ++dy)
            for (std::size_t dx = 0; dx < k; ++dx) sum += big.pixels[((oy * k + dy) * big.width + ox * k + dx) * 3 + c];
          const unsigned n = unsigned(k * k), expected = (2 * sum + n) / (2 * n);  // round half up
          wrong += r.pixels[(oy * 416 + ox) * 3 + c] != expected;
        }
    CHECK(wrong == 0);
  }
  // A constant image stays constant at any ratio.
  RgbImage flat;
  flat.width = 1241;
  flat.height = 376;
  flat.pixels.assign(1241 * 376 * 3, 201);
  for (std::uint8_t v : area_resize(flat).pixels) REQUIRE(v == 201);
  CHECK_THROWS_AS(area_resize(RgbImage{}), std::invalid_argument);
  CHECK_THROWS_AS(area_resize(flat, 0, 10), std::invalid_argument);
}

TEST_CASE("data/camera: PNG decoding to RGB (BGR, BGRA, grey, 16-bit)") {
  TempDir tmp;
  const int w = 9, h = 5;
  cv::Mat bgr(h, w, CV_8UC3), bgra(h, w, CV_8UC4), grey(h, w, CV_8UC1), bgr16(h, w, CV_16UC3), grey16(h, w, CV_16UC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const auto b = static_cast<std::uint8_t>(10 * x + y), g = static_cast<std::uint8_t>(20 * y + 3), r = static_cast<std::uint8_t>(200 - x);
      bgr.at<cv::Vec3b>(y, x) = {b, g, r};
      bgra.at<cv::Vec4b>(y, x) = {b, g, r, static_cast<std::uint8_t>(x * 25)};
      grey.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(x * 28 + y);
      bgr16.at<cv::Vec3w>(y, x) = {static_cast<std::uint16_t>(b * 257 + 3), static_cast<std::uint16_t>(g * 256 + 255),
                                   static_cast<std::uint16_t>(r * 256)};
      grey16.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(x * 7000 + y);
    }
  auto decode = [&](const cv::Mat& m, DecodedFormat& f) {
    const std::string path = tmp / "img.png";
    fusion::test::write_png(path, m);
    return read_png(path, &f);
  };
  auto px = [](const RgbImage& img, int y, int x, int c) { return int(img.pixels[(std::size_t(y) * img.width + x) * 3 + c]); };
  DecodedFormat f;
  const RgbImage a = decode(bgr, f);
  CHECK(f.channels == 3);
  CHECK(f.bit_depth == 8);
  const RgbImage b = decode(bgra, f);
  CHECK(f.channels == 4);
  const RgbImage c = decode(grey, f);
  CHECK(f.channels == 1);
  const RgbImage d = decode(bgr16, f);
  CHECK(f.bit_depth == 16);
  const RgbImage e = decode(grey16, f);
  CHECK(f.bit_depth == 16);
  for (const RgbImage* img : {&a, &b, &c, &d, &e}) {
    CHECK(img->width == std::size_t(w));
    CHECK(img->height == std::size_t(h));
  }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const cv::Vec3b v = bgr.at<cv::Vec3b>(y, x);
      for (int ch = 0; ch < 3; ++ch) {
        CHECK(px(a, y, x, ch) == v[2 - ch]);  // BGR -> RGB
        CHECK(px(b, y, x, ch) == v[2 - ch]);  // alpha dropped
        CHECK(px(c, y, x, ch) == grey.at<std::uint8_t>(y, x));
        CHECK(px(d, y, x, ch) == bgr16.at<cv::Vec3w>(y, x)[2 - ch] >> 8);
        CHECK(px(e, y, x, ch) == grey16.at<std::uint16_t>(y, x) >> 8);
      }
    }
}

TEST_CASE("data/camera: files that are not decodable PNGs give a DataError naming the file") {
  TempDir tmp;
  cv::Mat m(20, 30, CV_8UC3, cv::Scalar(1, 2, 3));
  const std::vector<std::uint8_t> png = fusion::test::encode_png(m);
  const std::string path = tmp / "x.png";

  CHECK_THROWS_WITH_AS(read_png(tmp / "missing.png"), doctest::Contains("missing.png: file: expected an existing file"), DataError);
  fusion::test::write_file(path, "", 0);
  CHECK_THROWS_WITH_AS(read_png(path), doctest::Contains("byte 0: expected the PNG signature"), DataError);
  const std::string jpeg = "\xff\xd8\xff\xe0 not a png";
  fusion::test::write_text(path, jpeg);
  CHECK_THROWS_WITH_AS(read_png(path), doctest::Contains("found ff d8 ff e0"), DataError);
  fusion::test::write_file(path, png.data(), png.size() - 5);
  CHECK_THROWS_WITH_AS(read_png(path), doctest::Contains("expected another chunk (up to IEND), found the end of the file after"),
                       DataError);
  fusion::test::write_file(path, png.data(), png.size() - 30);
  CHECK_THROWS_WITH_AS(read_png(path), doctest::Contains("(chunk \"IDAT\"): expected a chunk of"), DataError);
  fusion::test::write_file(path, png.data(), 30);
  CHECK_THROWS_WITH_AS(read_png(path), doctest::Contains("x.png: byte 8 (chunk \"IHDR\"): expected a chunk of 13 data bytes"), DataError);
  fusion::test::write_file(path, png.data(), 33);
  CHECK_THROWS_WITH_AS(read_png(path), doctest::Contains("x.png: byte 33: expected another chunk (up to IEND), found the end"), DataError);
  std::vector<std::uint8_t> huge = png;  // IHDR width/height at bytes 16..23, big-endian
  huge[16] = 0x00, huge[17] = 0x01, huge[18] = 0x86, huge[19] = 0xa0;  // 100000
  huge[20] = 0x00, huge[21] = 0x01, huge[22] = 0x86, huge[23] = 0xa0;
  CHECK_THROWS_WITH_AS(decode_png(huge, "huge.png"), doctest::Contains("huge.png: byte 16 (IHDR): expected an image of 1 to"), DataError);
  std::vector<std::uint8_t> flipped = png;
  flipped[png.size() - 20] ^= 0x40;  // inside the last IDAT
  CHECK_THROWS_WITH_AS(decode_png(flipped, "bad.png"), doctest::Contains("expected the CRC of its type and data"), DataError);
  std::filesystem::create_directories(tmp / "dir.png");
  CHECK_THROWS_WITH_AS(read_png(tmp / "dir.png"), doctest::Contains("expected a regular file, found a directory"), DataError);
  // Every prefix of a valid PNG, and the PNG with any one byte changed: a DataError or a decoded
  // image, never a crash.
  for (std::size_t n = 0; n < png.size(); n += 3) {
    try {
      (void)decode_png(std::span<const std::uint8_t>(png.data(), n), "prefix");
    } catch (const DataError&) {
    }
  }
  for (std::size_t i = 0; i < png.size(); ++i) {
    std::vector<std::uint8_t> b = png;
    b[i] ^= 0xa5;
    try {
      (void)decode_png(b, "changed");
    } catch (const DataError&) {
    }
  }
}

TEST_CASE("data/camera: the real KITTI image (FUSION_KITTI_SAMPLES)") {
  const char* dir = std::getenv("FUSION_KITTI_SAMPLES");
  if (!dir || !std::filesystem::exists(std::string(dir) + "/0000000000.png")) {
    MESSAGE("FUSION_KITTI_SAMPLES not set or without 0000000000.png: skipped");
    return;
  }
  DecodedFormat f;
  const RgbImage img = read_png(std::string(dir) + "/0000000000.png", &f);
  CHECK(img.width == 1242);
  CHECK(img.height == 375);
  CHECK(f.channels == 3);
  const RgbImage r = area_resize(img);
  CHECK(r.pixels.size() == kCameraInputHeight * kCameraInputWidth * 3);
}

TEST_CASE("data/camera: AreaResizer gives area_resize's bytes without allocating, padded rows too") {
  const std::size_t cases[][4] = {{1241, 376, 416, 128}, {1226, 370, 416, 128}, {37, 23, 5, 7}, {3, 2, 7, 5}};
  for (const auto& c : cases) {
    CAPTURE(c[0]);
    CAPTURE(c[1]);
    const RgbImage src = random_image(c[0], c[1], static_cast<std::uint32_t>(c[0] + 7 * c[1]));
    const RgbImage want = area_resize(src, c[2], c[3]);
    AreaResizer resizer(c[0], c[1], c[2], c[3]);
    std::vector<std::uint8_t> out(c[2] * c[3] * 3);
    REQUIRE(resizer.resize(src.pixels.data(), c[0] * 3, out));
    CHECK(out == want.pixels);
    const std::size_t stride = c[0] * 3 + 5;  // rows padded by 5 bytes of garbage
    std::vector<std::uint8_t> padded(stride * c[1], 0xA5);
    for (std::size_t y = 0; y < c[1]; ++y)
      std::copy_n(src.pixels.data() + y * c[0] * 3, c[0] * 3, padded.data() + y * stride);
    std::vector<std::uint8_t> out2(out.size());
    REQUIRE(resizer.resize(padded.data(), stride, out2));
    CHECK(out2 == want.pixels);
    std::vector<std::uint8_t> wrong(out.size() + 3);
    CHECK_FALSE(resizer.resize(src.pixels.data(), c[0] * 3, wrong));   // wrong output size
    CHECK_FALSE(resizer.resize(src.pixels.data(), c[0] * 3 - 1, out));  // stride shorter than a row
    CHECK_FALSE(resizer.resize(nullptr, c[0] * 3, out));
  }
  CHECK_THROWS_AS(AreaResizer(0, 10), std::invalid_argument);
}
