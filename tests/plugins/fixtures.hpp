#pragma once
// Fixtures shared by the plugin tests.
#include <catch2/catch.hpp>
#include <opencv2/core.hpp>

#include "efio/core/source.hpp"
#include "efio/events/depth.hpp"
#include "efio/plugins/sim/simulator.hpp"

namespace efio::test {

/// 0.1 s of every stream, starting at t = 1 s, with values a text or bag round trip must keep.
inline Batch smallSequence() {
  Batch b;
  for (int i = 0; i < 5000; ++i)
    b.events.push_back({1'000'000'000 + i * 20'001LL, static_cast<std::uint16_t>((i * 7) % 240),
                        static_cast<std::uint16_t>((i * 13) % 180), i % 3 == 0});
  for (int i = 0; i <= 100; ++i)
    b.imu.push_back({1'000'000'000 + i * 1'000'000LL, Eigen::Vector3d(0.1 * i, -9.81, 1.0 / 3.0),
                     Eigen::Vector3d(1e-3 * i, 0.25, -0.125)});
  for (int i = 0; i < 3; ++i) {
    Frame f;
    f.t = 1'010'000'000 + i * 41'666'667LL;
    f.image = cv::Mat(180, 240, CV_8UC1);
    cv::randu(f.image, 0, 255);
    b.frames.push_back(f);
  }
  for (int i = 0; i < 20; ++i)
    b.ground_truth.push_back({1'000'000'000 + i * 5'000'000LL,
                              SE3(SO3::exp(Eigen::Vector3d(0.01 * i, 0.2, -0.1)), Eigen::Vector3d(i, 2, 3))});
  return b;
}

/// Writes smallSequence() in slices of 20 ms, as a recorder would.
template <class Writer>
inline void writeSliced(Writer& w, const Batch& all) {
  for (efio::Timestamp t0 = 1'000'000'000; t0 < 1'200'000'000; t0 += 20'000'000) {
    Batch b;
    auto in = [&](efio::Timestamp t) { return t >= t0 && t < t0 + 20'000'000; };
    for (const auto& e : all.events) if (in(e.t)) b.events.push_back(e);
    for (const auto& s : all.imu) if (in(s.t)) b.imu.push_back(s);
    for (const auto& f : all.frames) if (in(f.t)) b.frames.push_back(f);
    for (const auto& g : all.ground_truth) if (in(g.t)) b.ground_truth.push_back(g);
    w.write(b);
  }
}

/// Two readings of the same data are identical.
inline void checkSame(const Batch& a, const Batch& b) {
  CHECK(a.events == b.events);
  CHECK(a.imu == b.imu);
  REQUIRE(a.frames.size() == b.frames.size());
  for (std::size_t i = 0; i < a.frames.size(); ++i) {
    CHECK(a.frames[i].t == b.frames[i].t);
    CHECK(cv::norm(a.frames[i].image, b.frames[i].image, cv::NORM_INF) == 0.0);
  }
  REQUIRE(a.ground_truth.size() == b.ground_truth.size());
  for (std::size_t i = 0; i < a.ground_truth.size(); ++i) {
    CHECK(a.ground_truth[i].t == b.ground_truth[i].t);
    CHECK((a.ground_truth[i].pose.matrix() - b.ground_truth[i].pose.matrix()).cwiseAbs().maxCoeff() < 1e-15);
  }
}

/// The true camera motion of a simulated sequence: T_{C(t_ref)}_{C(t)}.
struct SimMotion {
  const sim::SimSource* sim;
  Timestamp t_ref;
  bool reversed = false;  ///< a wrong motion: the same speed in the opposite direction
  Timestamp reference() const { return t_ref; }
  SE3 relative(Timestamp t) const {
    const SE3 T = sim->cameraPose(t_ref).inverse() * sim->cameraPose(t);
    return reversed ? T.inverse() : T;
  }
};

/// Landmarks with their exact depth, sampled every 8 px from the depth map the simulator
/// renders at time t (for depth sources in tests).
inline std::vector<events::LandmarkInView> depthLandmarks(const sim::SimSource& sim, Timestamp t) {
  const auto& cam = sim.renderer().camera();
  const int w = cam.width(), h = cam.height();
  std::vector<float> radiance(static_cast<std::size_t>(w * h)), depth(radiance.size());
  sim.renderer().render(sim.cameraPose(t), 1.0, false, radiance.data(), depth.data());
  std::vector<events::LandmarkInView> landmarks;
  for (int v = 2; v < h; v += 8)
    for (int u = 2; u < w; u += 8)
      landmarks.push_back({{static_cast<float>(u), static_cast<float>(v)}, depth[static_cast<std::size_t>(v * w + u)]});
  return landmarks;
}

}  // namespace efio::test
