// Scene descriptions in YAML (format in docs/simulator.md). Every invalid field is an
// error naming the file and the field.
#include "efio/io/calibration.hpp"  // io::detail::YamlFile: checked YAML access
#include "efio/plugins/sim/scene.hpp"

namespace efio::sim {

namespace {

Eigen::Vector3d vector3(const io::detail::YamlFile& f, const YAML::Node& node, const std::string& key,
                        const std::string& field) {
  const auto v = f.numbers(f.child(node, key, field), field, 3);
  return {v[0], v[1], v[2]};
}

double number(const io::detail::YamlFile& f, const YAML::Node& node, const std::string& key, const std::string& field,
              double fallback) {
  return node[key] ? f.finite(node[key], field) : fallback;
}

}  // namespace

Scene loadScene(const std::string& path) {
  const io::detail::YamlFile f(path);
  const YAML::Node& root = f.root();
  Scene s;
  s.name = root["name"] ? f.scalar<std::string>(root["name"], "name") : path;
  const YAML::Node cam = f.child(root, "camera", "camera");
  s.camera_position = vector3(f, cam, "position", "camera.position");
  s.look_at = vector3(f, cam, "look_at", "camera.look_at");
  s.background_albedo = static_cast<float>(number(f, root, "background_albedo", "background_albedo", 0.3));

  const YAML::Node textures = f.child(root, "textures", "textures");
  if (!textures.IsSequence() || textures.size() == 0) f.fail("textures", "expected a non-empty list");
  for (std::size_t i = 0; i < textures.size(); ++i) {
    const std::string p = "textures[" + std::to_string(i) + "].";
    const YAML::Node t = textures[i];
    TextureParams tp;
    try {
      tp.pattern = patternFromString(f.scalar<std::string>(f.child(t, "pattern", p + "pattern"), p + "pattern"));
    } catch (const ConfigError& e) {
      f.fail(p + "pattern", e.what());
    }
    tp.size = t["size"] ? f.scalar<int>(t["size"], p + "size") : tp.size;
    tp.texel_size = number(f, t, "texel_size", p + "texel_size", tp.texel_size);
    tp.seed = t["seed"] ? f.scalar<unsigned>(t["seed"], p + "seed") : static_cast<unsigned>(i + 1);
    tp.contrast = number(f, t, "contrast", p + "contrast", tp.contrast);
    if (tp.size < 16 || tp.size > 8192) f.fail(p + "size", "must be between 16 and 8192");
    if (!(tp.texel_size > 0)) f.fail(p + "texel_size", "must be positive");
    s.textures.emplace_back(tp);
  }
  auto textureIndex = [&](const YAML::Node& n, const std::string& field) {
    const int t = f.scalar<int>(f.child(n, "texture", field), field);
    if (t < 0 || t >= static_cast<int>(s.textures.size()))
      f.fail(field, "no texture " + std::to_string(t) + " (the scene has " + std::to_string(s.textures.size()) + ")");
    return t;
  };
  if (const YAML::Node rects = root["rectangles"]) {
    for (std::size_t i = 0; i < rects.size(); ++i) {
      const std::string p = "rectangles[" + std::to_string(i) + "].";
      const YAML::Node n = rects[i];
      Rectangle r;
      const Eigen::Vector3d center = vector3(f, n, "center", p + "center");
      r.u_axis = vector3(f, n, "u_axis", p + "u_axis");
      r.v_axis = vector3(f, n, "v_axis", p + "v_axis");
      if (r.u_axis.norm() < 1e-9 || r.v_axis.norm() < 1e-9 || std::abs(r.u_axis.normalized().dot(r.v_axis.normalized())) > 1e-6)
        f.fail(p + "v_axis", "u_axis and v_axis must be non-zero and orthogonal");
      r.u_axis.normalize();
      r.v_axis.normalize();
      const auto size = f.numbers(f.child(n, "size", p + "size"), p + "size", 2);
      if (!(size[0] > 0) || !(size[1] > 0)) f.fail(p + "size", "must be positive");
      r.width = size[0];
      r.height = size[1];
      r.corner = center - 0.5 * r.width * r.u_axis - 0.5 * r.height * r.v_axis;
      r.texture = textureIndex(n, p + "texture");
      s.rectangles.push_back(r);
    }
  }
  if (const YAML::Node boxes = root["boxes"]) {
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      const std::string p = "boxes[" + std::to_string(i) + "].";
      Box b;
      b.center = vector3(f, boxes[i], "center", p + "center");
      b.half_size = 0.5 * vector3(f, boxes[i], "size", p + "size");
      if ((b.half_size.array() <= 0).any()) f.fail(p + "size", "must be positive");
      b.texture = textureIndex(boxes[i], p + "texture");
      s.boxes.push_back(b);
    }
  }
  if (const YAML::Node spots = root["spotlights"]) {
    for (std::size_t i = 0; i < spots.size(); ++i) {
      const std::string p = "spotlights[" + std::to_string(i) + "].";
      Spotlight l;
      l.center = vector3(f, spots[i], "center", p + "center");
      l.radius = number(f, spots[i], "radius", p + "radius", l.radius);
      l.gain = number(f, spots[i], "gain", p + "gain", l.gain);
      if (!(l.radius > 0)) f.fail(p + "radius", "must be positive");
      if (!(l.gain >= 1)) f.fail(p + "gain", "must be at least 1");
      s.spotlights.push_back(l);
    }
  }
  if (s.rectangles.empty() && s.boxes.empty()) f.fail("rectangles", "the scene has no rectangle and no box");
  if ((s.look_at - s.camera_position).norm() < 1e-6) f.fail("camera.look_at", "equals camera.position");
  s.validate();
  return s;
}

}  // namespace efio::sim
