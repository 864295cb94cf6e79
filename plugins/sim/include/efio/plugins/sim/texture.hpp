#pragma once
// Procedural textures with a mip pyramid, sampled bilinearly at the level that matches the
// pixel footprint, so the renderer shows no aliasing at any distance.
#include <bit>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace efio::sim {

enum class TexturePattern {
  Blobs,   ///< random grey rectangles and ellipses: many corners (posters, boxes)
  Tiles,   ///< a irregular grid of tiles of random grey (floors)
  Shapes,  ///< a few large dark shapes on white (low texture)
};

TexturePattern patternFromString(const std::string& s);

struct TextureParams {
  TexturePattern pattern = TexturePattern::Blobs;
  int size = 512;             ///< texels per side
  double texel_size = 0.004;  ///< metres per texel
  unsigned seed = 1;
  double contrast = 1.0;      ///< scales deviations from mid grey
};

class Texture {
 public:
  explicit Texture(const TextureParams& params);
  /// Wraps an existing image (CV_32F albedo in [0, 1]).
  Texture(const cv::Mat& albedo, double texel_size);

  /// Albedo at texture coordinates (metres from the texture origin; the texture repeats),
  /// for a pixel footprint of `footprint` metres.
  float sample(float u_m, float v_m, float footprint) const;

  double texelSize() const { return texel_size_; }
  const cv::Mat& level(int i) const { return levels_[static_cast<std::size_t>(i)]; }

 private:
  void buildPyramid(const cv::Mat& base);
  float bilinear(int level, float u_m, float v_m) const;

  struct Level {
    const float* data;
    int stride, mask_x, mask_y;  // sizes are powers of two: wrapping is a mask
    float inv_scale;             // texels per metre
  };
  std::vector<cv::Mat> levels_;  // CV_32F, each half the previous
  std::vector<Level> view_;
  double texel_size_;
};

// Inline: called per pixel by the renderer.
inline float Texture::bilinear(int level, float u_m, float v_m) const {
  const Level& l = view_[static_cast<std::size_t>(level)];
  const float x = u_m * l.inv_scale - 0.5f, y = v_m * l.inv_scale - 0.5f;
  int ix = static_cast<int>(x), iy = static_cast<int>(y);  // floor, without a libm call
  ix -= x < static_cast<float>(ix);
  iy -= y < static_cast<float>(iy);
  const float ax = x - static_cast<float>(ix), ay = y - static_cast<float>(iy);
  const int x0 = ix & l.mask_x, y0 = iy & l.mask_y, x1 = (ix + 1) & l.mask_x, y1 = (iy + 1) & l.mask_y;
  const float* r0 = l.data + static_cast<std::ptrdiff_t>(y0) * l.stride;
  const float* r1 = l.data + static_cast<std::ptrdiff_t>(y1) * l.stride;
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x1]);
}

inline float Texture::sample(float u_m, float v_m, float footprint) const {
  // Level of detail: log2 of the footprint in base texels, blended between the two nearest
  // levels (trilinear), so nothing pops as the distance changes. log2 is read off the
  // float's exponent and mantissa (piecewise linear, exact at powers of two).
  const float texels = footprint / static_cast<float>(texel_size_);
  if (!(texels > 1.0f)) return bilinear(0, u_m, v_m);
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(texels);
  const float lod = static_cast<float>(static_cast<int>(bits >> 23) - 127) +
                    static_cast<float>(bits & 0x7FFFFFu) * (1.0f / 8388608.0f);
  const int max_level = static_cast<int>(view_.size()) - 1;
  const int l0 = std::min(static_cast<int>(lod), max_level);
  if (l0 == max_level) return bilinear(l0, u_m, v_m);
  const float w1 = lod - static_cast<float>(l0);
  return (1 - w1) * bilinear(l0, u_m, v_m) + w1 * bilinear(l0 + 1, u_m, v_m);
}

}  // namespace efio::sim
