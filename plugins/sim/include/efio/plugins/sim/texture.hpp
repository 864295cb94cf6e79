#pragma once
// Procedural textures with a mip pyramid, sampled bilinearly at the level that matches the
// pixel footprint, so the renderer shows no aliasing at any distance.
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
  float sample(double u_m, double v_m, double footprint) const;

  double texelSize() const { return texel_size_; }
  const cv::Mat& level(int i) const { return levels_[static_cast<std::size_t>(i)]; }

 private:
  void buildPyramid(const cv::Mat& base);
  float bilinear(int level, double u_m, double v_m) const;

  std::vector<cv::Mat> levels_;  // CV_32F, each half the previous
  std::vector<double> inv_scale_;  // texels per metre at each level
  double texel_size_;
};

}  // namespace efio::sim
