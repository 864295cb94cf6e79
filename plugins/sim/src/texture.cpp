#include "efio/plugins/sim/texture.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <random>

#include <opencv2/imgproc.hpp>

#include "efio/core/error.hpp"

namespace efio::sim {

TexturePattern patternFromString(const std::string& s) {
  if (s == "blobs") return TexturePattern::Blobs;
  if (s == "tiles") return TexturePattern::Tiles;
  if (s == "shapes") return TexturePattern::Shapes;
  throw ConfigError("unknown texture pattern '" + s + "' (blobs, tiles or shapes)");
}

namespace {

cv::Mat blobs(int n, std::mt19937& rng) {
  cv::Mat img(n, n, CV_32F, cv::Scalar(0.5));
  std::uniform_real_distribution<float> grey(0.08f, 0.95f);
  std::uniform_int_distribution<int> pos(0, n - 1), extent(n / 40 + 2, n / 8);
  const int count = (n * n) / 900;
  for (int i = 0; i < count; ++i) {
    const cv::Point c(pos(rng), pos(rng));
    const cv::Size half(extent(rng), extent(rng));
    const double g = grey(rng);
    if (rng() % 3 == 0) {
      cv::ellipse(img, c, half, static_cast<double>(rng() % 180), 0, 360, cv::Scalar(g), cv::FILLED, cv::LINE_AA);
    } else {
      cv::rectangle(img, c - cv::Point(half.width, half.height), c + cv::Point(half.width, half.height), cv::Scalar(g),
                    cv::FILLED, cv::LINE_8);
    }
  }
  return img;
}

cv::Mat tiles(int n, std::mt19937& rng) {
  cv::Mat img(n, n, CV_32F);
  std::uniform_real_distribution<float> grey(0.15f, 0.9f);
  const int tile = std::max(8, n / 16);
  for (int y = 0; y < n; y += tile)
    for (int x = 0; x < n; x += tile) {
      const int w = std::min(tile, n - x), h = std::min(tile, n - y);
      img(cv::Rect(x, y, w, h)).setTo(cv::Scalar(grey(rng)));
    }
  // grout lines and a few specks so corners are everywhere
  for (int k = 0; k <= n; k += tile) {
    cv::line(img, {k, 0}, {k, n}, cv::Scalar(0.05), 2);
    cv::line(img, {0, k}, {n, k}, cv::Scalar(0.05), 2);
  }
  return img;
}

cv::Mat shapes(int n, std::mt19937& rng) {
  cv::Mat img(n, n, CV_32F, cv::Scalar(0.92));
  std::uniform_int_distribution<int> pos(n / 8, n - n / 8), extent(n / 14, n / 7);
  for (int i = 0; i < 6; ++i) {
    const cv::Point c(pos(rng), pos(rng));
    const int r = extent(rng);
    const cv::Scalar dark(0.08);
    switch (i % 3) {
      case 0: cv::circle(img, c, r, dark, cv::FILLED, cv::LINE_AA); break;
      case 1: cv::rectangle(img, c - cv::Point(r, r / 2), c + cv::Point(r, r / 2), dark, cv::FILLED); break;
      default: {
        const std::vector<cv::Point> tri = {c + cv::Point(0, -r), c + cv::Point(r, r), c + cv::Point(-r, r)};
        cv::fillConvexPoly(img, tri, dark, cv::LINE_AA);
      }
    }
  }
  return img;
}

}  // namespace

Texture::Texture(const TextureParams& p) : texel_size_(p.texel_size) {
  if (p.size < 16 || p.size > 8192) throw ConfigError("texture size must be between 16 and 8192 texels");
  if (!(p.texel_size > 0.0)) throw ConfigError("texture texel_size must be positive");
  std::mt19937 rng(p.seed);
  cv::Mat img;
  switch (p.pattern) {
    case TexturePattern::Blobs: img = blobs(p.size, rng); break;
    case TexturePattern::Tiles: img = tiles(p.size, rng); break;
    case TexturePattern::Shapes: img = shapes(p.size, rng); break;
  }
  img = 0.5 + p.contrast * (img - 0.5);
  cv::GaussianBlur(img, img, cv::Size(0, 0), 1.5);  // band-limit: edges span ~1 pixel at 1.5 m
  cv::max(img, 0.02, img);
  cv::min(img, 1.0, img);
  buildPyramid(img);
}

Texture::Texture(const cv::Mat& albedo, double texel_size) : texel_size_(texel_size) {
  if (albedo.type() != CV_32F || albedo.empty()) throw ConfigError("texture image must be a non-empty CV_32F image");
  buildPyramid(albedo);
}

void Texture::buildPyramid(const cv::Mat& image) {
  // Sizes become powers of two (wrapping by mask); each level halves exactly.
  auto pow2 = [](int n) {
    int p = 1;
    while (p < n) p <<= 1;
    return p;
  };
  cv::Mat base = image;
  if (pow2(image.cols) != image.cols || pow2(image.rows) != image.rows) {
    cv::resize(image, base, cv::Size(pow2(image.cols), pow2(image.rows)), 0, 0, cv::INTER_LINEAR);
    texel_size_ *= static_cast<double>(image.cols) / base.cols;
  }
  levels_.push_back(base);
  while (levels_.back().cols > 8 && levels_.back().rows > 8) {
    cv::Mat down;
    cv::pyrDown(levels_.back(), down);
    levels_.push_back(down);
  }
  for (const cv::Mat& m : levels_)
    view_.push_back({m.ptr<float>(), static_cast<int>(m.step1()), m.cols - 1, m.rows - 1,
                     static_cast<float>(m.cols / (texel_size_ * levels_[0].cols))});
}

}  // namespace efio::sim
