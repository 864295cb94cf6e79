#pragma once
// Scenes for the simulator: textured rectangles and axis-aligned textured boxes, ray cast
// per pixel. Built-in scenes (poster, boxes, shapes) and scenes described in YAML.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "efio/core/se3.hpp"
#include "efio/plugins/sim/texture.hpp"

namespace efio::sim {

/// A planar textured patch: corner + two orthonormal in-plane axes and extents (m).
struct Rectangle {
  Eigen::Vector3d corner = Eigen::Vector3d::Zero();
  Eigen::Vector3d u_axis = Eigen::Vector3d::UnitX();
  Eigen::Vector3d v_axis = Eigen::Vector3d::UnitY();
  double width = 1.0, height = 1.0;
  int texture = 0;
  Eigen::Vector3d normal() const { return u_axis.cross(v_axis); }
};

/// An axis-aligned box (world axes), textured on every face.
struct Box {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d half_size = Eigen::Vector3d::Constant(0.25);
  int texture = 0;
};

/// A region of the scene lit `gain` times brighter (an HDR scene): a sphere of influence.
struct Spotlight {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius = 0.5;  ///< m; the gain falls off smoothly over the outer 30 %
  double gain = 100.0;
};

class Scene {
 public:
  std::string name;
  std::vector<Texture> textures;
  std::vector<Rectangle> rectangles;
  std::vector<Box> boxes;
  std::vector<Spotlight> spotlights;  ///< used when the HDR illumination is on
  float background_albedo = 0.3f;     ///< for rays that hit nothing
  /// Where the camera rests at the start and what it looks at (the trajectory moves
  /// around this pose).
  Eigen::Vector3d camera_position = Eigen::Vector3d(0, 0, 1);
  Eigen::Vector3d look_at = Eigen::Vector3d(0, 1, 1);

  /// Illumination gain of the spotlights at a point (1 outside them).
  double spotlightGain(const Eigen::Vector3d& p) const;

  /// T_W_C of a camera at camera_position looking at look_at, with the image x axis
  /// horizontal (world z up).
  SE3 startCameraPose() const;

  /// Checks indices and geometry (throws ConfigError naming the object) and prepares the
  /// scene for casting. Call after changing it.
  void validate();
  bool prepared() const { return normals_.size() == rectangles.size(); }

 private:
  std::vector<Eigen::Vector3d> normals_;  // of the rectangles
};

/// A built-in scene: "poster", "boxes" or "shapes".
Scene builtinScene(const std::string& name);
/// The names of the built-in scenes.
std::vector<std::string> builtinSceneNames();
/// A scene from a YAML file (see docs/simulator.md); errors name the file and field.
Scene loadScene(const std::string& yaml_path);

}  // namespace efio::sim
