#include "efio/plugins/sim/texture.hpp"

#include <cmath>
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
  cv::GaussianBlur(img, img, cv::Size(0, 0), 0.8);  // band-limit the base level
  cv::max(img, 0.02, img);
  cv::min(img, 1.0, img);
  buildPyramid(img);
}

Texture::Texture(const cv::Mat& albedo, double texel_size) : texel_size_(texel_size) {
  if (albedo.type() != CV_32F || albedo.empty()) throw ConfigError("texture image must be a non-empty CV_32F image");
  buildPyramid(albedo);
}

void Texture::buildPyramid(const cv::Mat& base) {
  levels_.push_back(base);
  while (levels_.back().cols > 8 && levels_.back().rows > 8) {
    cv::Mat down;
    cv::pyrDown(levels_.back(), down);
    levels_.push_back(down);
  }
  for (std::size_t l = 0; l < levels_.size(); ++l)
    inv_scale_.push_back(static_cast<double>(levels_[l].cols) / (texel_size_ * levels_[0].cols));
}

float Texture::bilinear(int level, double u_m, double v_m) const {
  const cv::Mat& img = levels_[static_cast<std::size_t>(level)];
  const double s = inv_scale_[static_cast<std::size_t>(level)];
  const double x = u_m * s - 0.5, y = v_m * s - 0.5;
  const double fx = std::floor(x), fy = std::floor(y);
  const float ax = static_cast<float>(x - fx), ay = static_cast<float>(y - fy);
  // the texture repeats; sizes need not be powers of two
  auto wrap = [](long i, int n) {
    i %= n;
    return static_cast<int>(i < 0 ? i + n : i);
  };
  const long ix = static_cast<long>(fx), iy = static_cast<long>(fy);
  const int x0 = wrap(ix, img.cols), y0 = wrap(iy, img.rows);
  const int x1 = x0 + 1 == img.cols ? 0 : x0 + 1, y1 = y0 + 1 == img.rows ? 0 : y0 + 1;
  const float* r0 = img.ptr<float>(y0);
  const float* r1 = img.ptr<float>(y1);
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x1]);
}

float Texture::sample(double u_m, double v_m, double footprint) const {
  // Level of detail: log2 of the footprint in base texels, blended between the two nearest
  // levels (trilinear), so nothing pops as the distance changes.
  const double texels = footprint / texel_size_;
  if (texels <= 1.0) return bilinear(0, u_m, v_m);
  int exponent;
  const double mantissa = std::frexp(texels, &exponent);  // texels = m · 2^e, m in [0.5, 1)
  const double lod = (exponent - 1) + (2.0 * mantissa - 1.0);  // piecewise-linear log2
  const int max_level = static_cast<int>(levels_.size()) - 1;
  const int l0 = std::min(static_cast<int>(lod), max_level);
  if (l0 == max_level) return bilinear(l0, u_m, v_m);
  const float w1 = static_cast<float>(lod - l0);
  return (1 - w1) * bilinear(l0, u_m, v_m) + w1 * bilinear(l0 + 1, u_m, v_m);
}

}  // namespace efio::sim
