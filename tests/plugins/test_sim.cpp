#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <map>
#include <set>

#include <opencv2/core.hpp>

#include "efio/imu/propagation.hpp"
#include "efio/io/calibration.hpp"
#include "efio/plugins/ecd/ecd_source.hpp"
#include "efio/plugins/ecd/ecd_writer.hpp"
#include "efio/plugins/sim/simulator.hpp"
#include "../test_helpers.hpp"

using efio::Batch;
using efio::sim::SimParams;
using efio::sim::SimSource;

namespace {

SimParams shortSequence(const std::string& scene, double duration = 0.9) {
  SimParams p;
  p.scene = scene;
  p.trajectory.static_duration = 0.3;
  p.trajectory.ramp_duration = 0.2;
  p.trajectory.duration = duration;
  p.trajectory.start_amplitude = 1.0;  // full speed right away
  return p;
}

// 1 s of a still camera before the poster, without background noise (only the scene's
// events), the light a fiftieth from `off_start` for `off_duration` s.
SimParams stillInTheDark(double off_start, double off_duration) {
  SimParams p = shortSequence("poster", 1.0);
  p.trajectory.static_duration = 1.0;
  p.events.noise_rate = 0;
  p.illumination.lights_off_start = off_start;
  p.illumination.lights_off_duration = off_duration;
  return p;
}

Batch drain(SimSource& sim, efio::Timestamp until = INT64_MAX) {
  Batch all;
  while (auto b = sim.next()) {
    all.events.insert(all.events.end(), b->events.begin(), b->events.end());
    all.imu.insert(all.imu.end(), b->imu.begin(), b->imu.end());
    all.frames.insert(all.frames.end(), b->frames.begin(), b->frames.end());
    all.ground_truth.insert(all.ground_truth.end(), b->ground_truth.begin(), b->ground_truth.end());
    if (!b->ground_truth.empty() && b->ground_truth.back().t >= until) break;
  }
  return all;
}

std::vector<float> logImage(const SimSource& sim, efio::Timestamp t) {
  std::vector<float> img(240 * 180);
  sim.renderer().render(sim.cameraPose(t), sim.illumination(t), sim.params().illumination.hdr, img.data());
  for (float& v : img) v = std::log(v + static_cast<float>(sim.params().events.log_eps));
  return img;
}

}  // namespace

TEST_CASE("simulated events agree with the rendered log intensity", "[sim]") {
  for (const char* scene : {"poster", "boxes"}) {
    SimParams p = shortSequence(scene, 0.7);
    p.events.noise_rate = 0;
    p.events.refractory = 0;
    p.frames.enabled = false;
    SimSource sim(p);
    const Batch all = drain(sim);
    REQUIRE(all.events.size() > 10000);
    // Per pixel, the polarity-signed sum of thresholds equals the change of log intensity
    // from t = 0 to the end, up to less than one threshold (the part not yet crossed).
    std::vector<double> sum(240 * 180, 0.0);
    std::size_t unordered = 0, off_grid = 0;
    for (std::size_t k = 0; k < all.events.size(); ++k) {
      const auto& e = all.events[k];
      unordered += k > 0 && e.t < all.events[k - 1].t;
      off_grid += e.t % 1000 != 0;  // 1 µs resolution
      const std::size_t i = static_cast<std::size_t>(e.y) * 240 + e.x;
      sum[i] += e.polarity ? sim.thresholdsOn()[i] : -sim.thresholdsOff()[i];
    }
    CHECK(unordered == 0);
    CHECK(off_grid == 0);
    const auto L0 = logImage(sim, 0), L1 = logImage(sim, sim.duration());
    std::size_t bad = 0;
    for (std::size_t i = 0; i < sum.size(); ++i) {
      const double residual = (L1[i] - L0[i]) - sum[i];
      const double c = residual > 0 ? sim.thresholdsOn()[i] : sim.thresholdsOff()[i];
      bad += std::abs(residual) >= c + 1e-4;
    }
    INFO(scene << ": " << all.events.size() << " events, " << bad << " pixels off");
    CHECK(bad == 0);
  }
}

TEST_CASE("simulated IMU samples integrate back to the ground truth over 1 s", "[sim]") {
  for (bool noise : {false, true}) {
    SimParams p = shortSequence("poster", 1.5);
    p.frames.enabled = false;
    p.events.enabled = false;
    p.imu.noise = noise;
    SimSource sim(p);
    const Batch all = drain(sim);
    const efio::Timestamp t0 = efio::milliseconds(400), t1 = efio::milliseconds(1400);
    std::vector<efio::ImuSample> window;
    for (const auto& s : all.imu)
      if (s.t >= t0 && s.t <= t1) window.push_back(s);
    REQUIRE(window.size() == 1001);
    const auto k0 = sim.trajectory().at(t0), k1 = sim.trajectory().at(t1);
    efio::imu::NavState start;
    start.t = t0;
    start.T_W_B = k0.T_W_B;
    start.v_W = k0.v_W;
    start.bias.gyro = sim.gyroBias();  // the walk over 1 s is far below the white noise
    start.bias.acc = sim.accBias();
    const auto end = efio::imu::propagate(start, window);
    const double dp = (end.T_W_B.translation() - k1.T_W_B.translation()).norm();
    const double dr = (end.T_W_B.so3().inverse() * k1.T_W_B.so3()).log().norm();
    INFO("noise " << noise << ": position error " << dp << " m, rotation error " << dr << " rad");
    // Noise-free: the midpoint rule's error. Noisy: 3 sigma of white noise over 1 s is
    // ~2 cm (accelerometer 8e-3 m/s²/√Hz, gyro 1.2e-3 rad/s/√Hz tilting gravity).
    CHECK(dp < (noise ? 0.05 : 5e-4));
    CHECK(dr < (noise ? 0.01 : 1e-5));
    CHECK(k1.v_W.norm() > 0.05);  // it did move
  }
}

TEST_CASE("a known 3D point projects where the renderer draws it", "[sim]") {
  const efio::sim::Scene scene = efio::sim::builtinScene("poster");
  const auto rig = efio::sim::defaultSimRig();
  const auto& cam = rig.cameras.front().camera;
  const efio::sim::Renderer renderer(scene, cam);
  const efio::SE3 T_W_C =
      scene.startCameraPose() * efio::SE3(efio::SO3::exp(Eigen::Vector3d(0.05, -0.1, 0.02)), Eigen::Vector3d(0.1, 0.05, 0.2));
  std::vector<float> radiance(240 * 180), depth(240 * 180);
  renderer.render(T_W_C, 1.0, false, radiance.data(), depth.data());
  // Every pixel's depth back-projects onto the poster plane (y = 1.5) or the wall (y = 1.6).
  std::size_t on_plane = 0;
  for (int v = 0; v < 180; v += 7)
    for (int u = 0; u < 240; u += 7) {
      const Eigen::Vector3d p_W = T_W_C * (depth[static_cast<std::size_t>(v * 240 + u)] * cam.backProject(Eigen::Vector2d(u, v)));
      on_plane += std::abs(p_W.y() - 1.5) < 1e-3 || std::abs(p_W.y() - 1.6) < 1e-3;
    }
  CHECK(on_plane == 35 * 26);
  // A point of the poster projects to a pixel whose depth is the point's depth.
  const Eigen::Vector3d p_W(0.3, 1.5, 0.8);
  const Eigen::Vector3d p_C = T_W_C.inverse() * p_W;
  const auto px = cam.project(p_C);
  REQUIRE(px);
  const int u = static_cast<int>(std::lround(px->x())), v = static_cast<int>(std::lround(px->y()));
  CHECK(std::abs(depth[static_cast<std::size_t>(v * 240 + u)] - p_C.z()) < 2e-3);
}

TEST_CASE("the simulator is deterministic for a seed", "[sim]") {
  SimParams p = shortSequence("shapes", 0.6);
  SimSource a(p), b(p);
  const Batch ba = drain(a), bb = drain(b);
  CHECK(ba.events == bb.events);
  CHECK(ba.imu == bb.imu);
  REQUIRE(ba.frames.size() == bb.frames.size());
  CHECK(cv::norm(ba.frames.back().image, bb.frames.back().image, cv::NORM_INF) == 0.0);
  p.seed = 2;
  SimSource c(p);
  CHECK(drain(c).events != ba.events);
}

TEST_CASE("frames: exposure, HDR saturation", "[sim]") {
  SimParams p = shortSequence("poster", 0.6);
  p.events.noise_rate = 0;
  for (bool hdr : {false, true}) {
    p.illumination.hdr = hdr;
    SimSource sim(p);
    const Batch all = drain(sim);
    REQUIRE(all.frames.size() == 14);
    const auto& f = all.frames.back();
    REQUIRE(f.exposure);
    CHECK(*f.exposure == p.frames.exposure);
    const double saturated = cv::countNonZero(f.image >= 255) / static_cast<double>(f.image.total());
    INFO("hdr " << hdr << ": " << 100 * saturated << " % saturated, mean " << cv::mean(f.image)[0]);
    CHECK(cv::mean(f.image)[0] > 60.0);
    if (hdr) {
      CHECK(saturated > 0.05);  // the spotlight burns out part of the image
    } else {
      CHECK(saturated < 0.001);
    }
  }
}

TEST_CASE("frames under auto-exposure settle at the target and expose longer in the dark", "[sim]") {
  SimParams p = shortSequence("poster", 1.6);
  p.frames.auto_exposure.enabled = true;  // the DAVIS source's controller: a mean of 70 DN
  p.illumination.lights_off_start = 0.8;
  p.illumination.lights_off_duration = 0.5;
  SimSource sim(p);
  const Batch all = drain(sim);
  REQUIRE(all.frames.size() > 30);
  REQUIRE(all.frames.front().exposure);
  CHECK(*all.frames.front().exposure == p.frames.exposure);  // the first frame's is the one given
  CHECK(cv::mean(all.frames.front().image)[0] > 90.0);        // too bright at 5 ms
  for (const auto& f : all.frames) {
    const double t = efio::nsToSeconds(f.t), mean = cv::mean(f.image)[0], ms = 1e-6 * static_cast<double>(*f.exposure);
    INFO("frame at " << t << " s: " << ms << " ms, mean " << mean);
    CHECK(ms <= 30.0);  // the controller's upper bound (below the frame period)
    if (t > 0.4 && t < 0.78) CHECK(std::abs(mean - 70.0) < 10.0);
    if (t > 1.1 && t < 1.29) CHECK(ms == Approx(30.0));  // a fiftieth of the light: as long as allowed
  }
  CHECK(*all.frames[12].exposure < p.frames.exposure);  // half a second in: shortened to reach 70
  p.frames.auto_exposure.target = 300;
  CHECK_THROWS_WITH(SimSource(p), "auto-exposure target must be within (0, 255)");
}

TEST_CASE("pixels of a limited bandwidth answer the lights going out late", "[sim]") {
  // A still camera, no noise: the only events are the switch's (dims over 0.50-0.52 s).
  SimParams p = stillInTheDark(0.5, 0.4);
  auto offEvents = [&](double bandwidth_hz) {
    p.events.bandwidth_hz = bandwidth_hz;
    SimSource sim(p);
    const Batch all = drain(sim);
    std::size_t during = 0, after = 0, brighter = 0;
    for (const auto& e : all.events) {
      const double t = efio::nsToSeconds(e.t);
      if (t >= 0.5 && t < 0.9) (e.polarity ? brighter : t < 0.53 ? during : after) += 1;
    }
    CHECK(brighter == 0);
    return std::pair{during, after};
  };
  const auto [ideal_during, ideal_after] = offEvents(0.0);
  INFO("ideal pixels: " << ideal_during << " OFF events in the switch, " << ideal_after << " after it");
  CHECK(ideal_during > 10000);
  CHECK(ideal_after == 0);
  // 300 Hz at radiance 1: about 2.7 Hz at the poster's mean radiance in the dark (a 60 ms
  // time constant): the pixels slow down as they dim, and much of the fall is signalled
  // after the switch.
  const auto [slow_during, slow_after] = offEvents(300.0);
  INFO("300 Hz pixels: " << slow_during << " OFF events in the switch, " << slow_after << " after it");
  CHECK(slow_after > ideal_during / 3);
  CHECK(slow_during < ideal_during * 2 / 3);
  p.events.bandwidth_hz = -1;
  CHECK_THROWS_WITH(SimSource(p), "SimSource: the pixels' bandwidth must be at least 0 Hz");
}

TEST_CASE("hot pixels fire at their rate in the light and the dark, and change nothing else", "[sim]") {
  // A still camera without noise, the lights out for half of the run.
  SimParams p = stillInTheDark(0.4, 0.5);
  auto perPixel = [&](int hot) {
    p.events.hot_pixels = hot;
    p.events.hot_rate_min = p.events.hot_rate_max = 1000.0;
    SimSource sim(p);
    std::map<std::pair<int, int>, std::vector<efio::Event>> events;
    for (const auto& e : drain(sim).events) events[{e.x, e.y}].push_back(e);
    return events;
  };
  const auto plain = perPixel(0);
  const auto with_hot = perPixel(5);
  int hot_found = 0;
  std::size_t scene_events_lost = 0;
  for (const auto& [px, events] : with_hot) {
    // What a pixel fires beyond the scene's own events (the switches of the light, here).
    std::multiset<std::pair<efio::Timestamp, bool>> extra;
    for (const auto& e : events) extra.insert({e.t, e.polarity});
    if (plain.count(px))
      for (const auto& e : plain.at(px)) {
        const auto it = extra.find({e.t, e.polarity});
        if (it == extra.end()) ++scene_events_lost;
        else extra.erase(it);
      }
    if (extra.empty()) continue;
    ++hot_found;
    INFO("hot pixel (" << px.first << ", " << px.second << "): " << extra.size() << " events of its own in 1 s");
    CHECK(extra.size() >= 970);
    CHECK(extra.size() <= 1030);
    std::size_t in_dark = 0, on = 0;
    for (const auto& [t, polarity] : extra) {
      in_dark += efio::nsToSeconds(t) >= 0.45 && efio::nsToSeconds(t) < 0.85;
      on += polarity;
    }
    CHECK(in_dark > 350);  // 400 expected: the dark does not quiet them
    CHECK((on == 0 || on == extra.size()));
  }
  CHECK(hot_found == 5);
  CHECK(scene_events_lost == 0);
  CHECK(with_hot.size() >= plain.size());
  p.events.hot_pixels = -1;
  CHECK_THROWS_WITH(SimSource(p), "SimSource: hot pixels need a count of at least 0 and rates 0 < min <= max");
}

TEST_CASE("lights off: frames nearly black, events still present", "[sim]") {
  SimParams p = shortSequence("poster", 1.6);
  p.illumination.lights_off_start = 0.8;
  p.illumination.lights_off_duration = 0.5;
  SimSource sim(p);
  const Batch all = drain(sim);
  for (const auto& f : all.frames) {
    const double t = efio::nsToSeconds(f.t), mean = cv::mean(f.image)[0];
    INFO("frame at " << t << " s, mean " << mean);
    if (t > 0.83 && t < 1.29) CHECK(mean < 8.0);
    if (t < 0.78 || t > 1.36) CHECK(mean > 60.0);
  }
  std::size_t lit = 0, dark = 0;
  for (const auto& e : all.events) {
    const double t = efio::nsToSeconds(e.t);
    lit += t > 0.55 && t < 0.75;
    dark += t > 0.9 && t < 1.1;
  }
  INFO("events lit " << lit << ", dark " << dark);
  CHECK(dark * 5 > lit);  // the event camera still sees (log intensity is scale-free)
}

TEST_CASE("efio_sim output reads back through the ECD plugin with its calibration", "[sim]") {
  const auto dir = efio::test::scratchDir("sim-ecd");
  SimParams p = shortSequence("boxes", 0.6);
  SimSource sim(p);
  std::size_t events = 0, frames = 0, imu = 0;
  {
    efio::ecd::EcdWriter writer(dir);
    while (auto b = sim.next()) {
      events += b->events.size();
      frames += b->frames.size();
      imu += b->imu.size();
      writer.write(*b);
    }
  }
  efio::io::writeEcdCalib((dir / "calib.txt").string(), p.rig.cameras.front().camera);
  efio::io::writeKalibrRig((dir / "camchain-imucam.yaml").string(), (dir / "imu.yaml").string(), p.rig);
  efio::ecd::EcdSource source(dir);
  std::size_t read_events = 0, read_frames = 0, read_imu = 0;
  while (auto b = source.next()) {
    read_events += b->events.size();
    read_frames += b->frames.size();
    read_imu += b->imu.size();
  }
  CHECK(read_events == events);
  CHECK(read_frames == frames);
  CHECK(read_imu == imu);
  const auto rig = efio::io::readRig((dir / "camchain-imucam.yaml").string());
  CHECK(rig.cameras.front().camera.fx() == p.rig.cameras.front().camera.fx());
  CHECK(rig.imu.gyro_noise_density == p.rig.imu.gyro_noise_density);
  CHECK(rig.warnings.empty());
}

TEST_CASE("a scene YAML with an error names the file and the field", "[sim]") {
  const auto dir = efio::test::scratchDir("sim-yaml");
  const std::string good = R"(name: test
camera: {position: [0, 0, 1], look_at: [0, 1.5, 1]}
textures:
  - {pattern: blobs, size: 256, texel_size: 0.01}
rectangles:
  - {center: [0, 1.5, 1], u_axis: [1, 0, 0], v_axis: [0, 0, 1], size: [2, 2], texture: 0}
boxes:
  - {center: [0.5, 1.0, 0.5], size: [0.2, 0.2, 0.2], texture: 0}
)";
  const auto path = (dir / "scene.yaml").string();
  auto write = [&](const std::string& text) { std::ofstream(path) << text; };
  write(good);
  const auto scene = efio::sim::loadScene(path);
  CHECK(scene.name == "test");
  CHECK(scene.rectangles.size() == 1);
  CHECK(scene.boxes.size() == 1);
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  write(replaced("pattern: blobs", "pattern: zebra"));
  CHECK_THROWS_WITH(efio::sim::loadScene(path),
                    path + ": field 'textures[0].pattern': unknown texture pattern 'zebra' (blobs, tiles or shapes)");
  write(replaced("texture: 0}\nboxes", "texture: 3}\nboxes"));
  CHECK_THROWS_WITH(efio::sim::loadScene(path), path + ": field 'rectangles[0].texture': no texture 3 (the scene has 1)");
  write(replaced("v_axis: [0, 0, 1]", "v_axis: [1, 0, 1]"));
  CHECK_THROWS_WITH(efio::sim::loadScene(path), path + ": field 'rectangles[0].v_axis': u_axis and v_axis must be non-zero and orthogonal");
  write(replaced("size: [0.2, 0.2, 0.2]", "size: [0.2, 0.2]"));
  CHECK_THROWS_WITH(efio::sim::loadScene(path), path + ": field 'boxes[0].size': expected 3 numbers, got 2");
  write(replaced("camera: {position: [0, 0, 1], look_at: [0, 1.5, 1]}\n", ""));
  CHECK_THROWS_WITH(efio::sim::loadScene(path), path + ": field 'camera': missing");
  SimParams p;
  p.scene = "no-such-scene";
  CHECK_THROWS_WITH(SimSource(p), "unknown scene 'no-such-scene' (poster, boxes, shapes, or a YAML file)");
}
