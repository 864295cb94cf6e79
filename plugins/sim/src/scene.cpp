#include "efio/plugins/sim/scene.hpp"

#include <cmath>
#include <limits>

#include "efio/core/error.hpp"

namespace efio::sim {

double Scene::spotlightGain(const Eigen::Vector3d& p) const {
  double gain = 1.0;
  for (const Spotlight& s : spotlights) {
    const double r = (p - s.center).norm() / s.radius;  // 1 at the edge
    if (r >= 1.0) continue;
    const double x = std::clamp((1.0 - r) / 0.3, 0.0, 1.0);  // smooth over the outer 30 %
    const double w = x * x * (3 - 2 * x);
    gain = std::max(gain, 1.0 + (s.gain - 1.0) * w);
  }
  return gain;
}

SE3 Scene::startCameraPose() const {
  const Eigen::Vector3d z = (look_at - camera_position).normalized();  // optical axis
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());               // image x: horizontal, to the right
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);  // image y: down
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return SE3(SO3(R), camera_position);
}

void Scene::validate() {
  auto checkTexture = [&](int t, const std::string& what) {
    if (t < 0 || t >= static_cast<int>(textures.size()))
      throw ConfigError("scene '" + name + "': " + what + " uses texture " + std::to_string(t) + ", but the scene has " +
                        std::to_string(textures.size()));
  };
  for (std::size_t i = 0; i < rectangles.size(); ++i) {
    const auto& r = rectangles[i];
    const std::string what = "rectangle " + std::to_string(i);
    checkTexture(r.texture, what);
    if (!(r.width > 0) || !(r.height > 0)) throw ConfigError("scene '" + name + "': " + what + " needs a positive size");
    if (std::abs(r.u_axis.norm() - 1) > 1e-6 || std::abs(r.v_axis.norm() - 1) > 1e-6 || std::abs(r.u_axis.dot(r.v_axis)) > 1e-6)
      throw ConfigError("scene '" + name + "': " + what + " needs orthonormal u and v axes");
  }
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    checkTexture(boxes[i].texture, "box " + std::to_string(i));
    if ((boxes[i].half_size.array() <= 0).any())
      throw ConfigError("scene '" + name + "': box " + std::to_string(i) + " needs a positive size");
  }
  if ((look_at - camera_position).norm() < 1e-6) throw ConfigError("scene '" + name + "': look_at equals camera_position");
  normals_.clear();
  for (const auto& r : rectangles) normals_.push_back(r.normal());
}

namespace {

Rectangle wall(const Eigen::Vector3d& center, const Eigen::Vector3d& u, const Eigen::Vector3d& v, double w, double h, int tex) {
  Rectangle r;
  r.u_axis = u.normalized();
  r.v_axis = v.normalized();
  r.corner = center - 0.5 * w * r.u_axis - 0.5 * h * r.v_axis;
  r.width = w;
  r.height = h;
  r.texture = tex;
  return r;
}

}  // namespace

std::vector<std::string> builtinSceneNames() { return {"poster", "boxes", "shapes"}; }

Scene builtinScene(const std::string& name) {
  Scene s;
  s.name = name;
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Z = Eigen::Vector3d::UnitZ();
  if (name == "poster") {
    // A textured poster 1.5 m in front of the camera on a textured wall.
    s.textures.emplace_back(TextureParams{TexturePattern::Blobs, 1024, 0.0025, 11, 1.0});
    s.textures.emplace_back(TextureParams{TexturePattern::Tiles, 512, 0.01, 12, 0.6});
    s.rectangles.push_back(wall({0, 1.5, 1.0}, X, Z, 2.4, 1.8, 0));
    s.rectangles.push_back(wall({0, 1.6, 1.0}, X, Z, 12.0, 8.0, 1));
    s.camera_position = {0, 0, 1.0};
    s.look_at = {0, 1.5, 1.0};
    s.spotlights.push_back({{-0.5, 1.5, 1.2}, 0.6, 100.0});
  } else if (name == "boxes") {
    // Boxes on a floor in front of a wall: depths from 0.5 m (floor, near boxes) to 3 m.
    s.textures.emplace_back(TextureParams{TexturePattern::Blobs, 1024, 0.003, 21, 1.0});
    s.textures.emplace_back(TextureParams{TexturePattern::Tiles, 512, 0.006, 22, 1.0});
    s.textures.emplace_back(TextureParams{TexturePattern::Blobs, 512, 0.003, 23, 0.9});
    s.rectangles.push_back(wall({0, 3.0, 1.5}, X, Z, 10.0, 4.0, 0));                     // wall
    s.rectangles.push_back(wall({0, 1.5, 0.0}, X, Eigen::Vector3d::UnitY(), 10.0, 4.0, 1));  // floor
    s.boxes.push_back({{-0.5, 1.4, 0.25}, {0.25, 0.25, 0.25}, 2});
    s.boxes.push_back({{0.45, 1.0, 0.15}, {0.2, 0.15, 0.15}, 2});
    s.boxes.push_back({{0.1, 2.2, 0.4}, {0.3, 0.3, 0.4}, 2});
    s.boxes.push_back({{-1.0, 2.5, 0.3}, {0.3, 0.3, 0.3}, 2});
    s.camera_position = {0, -0.2, 1.1};
    s.look_at = {0, 1.8, 0.4};
    s.spotlights.push_back({{0.1, 2.2, 0.5}, 0.6, 100.0});
  } else if (name == "shapes") {
    // Simple dark shapes on a white wall: low texture.
    s.textures.emplace_back(TextureParams{TexturePattern::Shapes, 1024, 0.0025, 31, 1.0});
    s.rectangles.push_back(wall({0, 1.3, 1.0}, X, Z, 2.56, 2.56, 0));
    s.background_albedo = 0.9f;
    s.camera_position = {0, 0, 1.0};
    s.look_at = {0, 1.3, 1.0};
    s.spotlights.push_back({{0.4, 1.3, 1.0}, 0.5, 100.0});
  } else {
    throw ConfigError("unknown scene '" + name + "' (poster, boxes, shapes, or a YAML file)");
  }
  s.validate();
  return s;
}

}  // namespace efio::sim
