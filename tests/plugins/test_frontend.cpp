// The frontend on simulated standard frames and event frames with exact ground truth.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <tuple>

#include <opencv2/video/tracking.hpp>

#include "efio/events/event_frame.hpp"
#include "efio/events/window.hpp"
#include "efio/features/draw.hpp"
#include "efio/features/frontend.hpp"
#include "efio/plugins/image/image_file.hpp"
#include "efio/plugins/sim/simulator.hpp"
#include "../test_helpers.hpp"
#include "fixtures.hpp"

using efio::features::FastGridDetector;
using efio::features::Frontend;
using efio::features::PyramidalKlt;

namespace {

using TrueMotion = efio::test::SimMotion;

struct Sequence {
  std::unique_ptr<efio::sim::SimSource> sim;
  std::vector<efio::Frame> frames;
  efio::EventBuffer events{20'000'000};
};

// 2.5 s of the poster at moderate speed (planar: the true 3D point of any pixel is known).
Sequence& sequence() {
  static Sequence s = [] {
    Sequence q;
    efio::sim::SimParams p;
    p.scene = "poster";
    p.trajectory.static_duration = 0.3;
    p.trajectory.ramp_duration = 0.3;
    p.trajectory.duration = 2.5;
    p.trajectory.start_amplitude = 0.6;
    p.imu.enabled = false;
    q.sim = std::make_unique<efio::sim::SimSource>(p);
    while (auto b = q.sim->next()) {
      q.events.push(b->events);
      for (auto& f : b->frames) q.frames.push_back(std::move(f));
    }
    return q;
  }();
  return s;
}

// The world point seen at a pixel at time t (from the rendered depth map).
Eigen::Vector3d truePoint(const efio::sim::SimSource& sim, efio::Timestamp t, const Eigen::Vector2f& px) {
  std::vector<float> radiance(240 * 180), depth(240 * 180);
  const efio::SE3 T_W_C = sim.cameraPose(t);
  sim.renderer().render(T_W_C, 1.0, false, radiance.data(), depth.data());
  const int u = std::clamp(static_cast<int>(std::lround(px.x())), 0, 239), v = std::clamp(static_cast<int>(std::lround(px.y())), 0, 179);
  // the poster is planar: intersect the exact ray with the plane through the depth sample
  const Eigen::Vector3d ray = sim.renderer().camera().backProject(px.cast<double>());
  const Eigen::Vector3d on_plane = T_W_C * (depth[static_cast<std::size_t>(v * 240 + u)] * sim.renderer().camera().backProject(Eigen::Vector2d(u, v)));
  const Eigen::Vector3d o = T_W_C.translation(), d = T_W_C.so3() * ray;
  return o + (on_plane.y() - o.y()) / d.y() * d;  // the poster and wall are planes y = const
}

struct Evaluation {
  double median_error = 0;
  double median_length = 0;
  double median_depth_error = 0;
  std::size_t persistent = 0;
  std::vector<efio::features::Track> last_tracks;
};

template <class ImageOf>
Evaluation runFrontend(const Sequence& s, ImageOf imageOf, cv::Mat* picture = nullptr) {
  const auto& cam = s.sim->renderer().camera();
  Frontend<FastGridDetector, PyramidalKlt> frontend(cam);
  std::map<std::uint64_t, Eigen::Vector3d> truth;  // the true point of each track
  std::map<std::uint64_t, std::size_t> length;
  std::vector<double> errors, depth_errors;
  for (std::size_t k = 0; k < s.frames.size(); ++k) {
    const auto& f = s.frames[k];
    const cv::Mat image = imageOf(k);
    const efio::SE3 T_W_C = s.sim->cameraPose(f.t);
    frontend.process(k, image, T_W_C);
    for (const auto& t : frontend.tracks()) {
      if (!truth.count(t.id)) {
        truth[t.id] = truePoint(*s.sim, s.frames[t.history.front().frame].t, t.history.front().px);
        continue;
      }
      ++length[t.id];
      const auto px = cam.project(T_W_C.inverse() * truth[t.id]);
      if (px) errors.push_back((*px - t.px.cast<double>()).norm());

    }
    if (picture && k == s.frames.size() - 1) *picture = efio::features::drawTracks(image, frontend.tracks());
  }
  Evaluation e;
  for (const auto& t : frontend.tracks())
    if (t.persistent) {
      const Eigen::Vector3d p_C = s.sim->cameraPose(s.frames.back().t).inverse() * truth[t.id];
      const Eigen::Vector3d q_C = s.sim->cameraPose(s.frames.back().t).inverse() * t.p_W;
      depth_errors.push_back(std::abs(q_C.z() - p_C.z()) / p_C.z());
      ++e.persistent;
    }
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 1e9;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  std::vector<double> lengths;
  for (const auto& [id, n] : length) lengths.push_back(static_cast<double>(n));
  e.median_error = median(errors);
  e.median_length = median(lengths);
  e.median_depth_error = median(depth_errors);
  e.last_tracks = frontend.tracks();
  return e;
}

}  // namespace

TEST_CASE("frontend on standard frames: sub-0.3 px tracks, long tracks, landmarks within 2 percent in depth", "[frontend][sim]") {
  const Sequence& s = sequence();
  cv::Mat picture;
  const Evaluation e = runFrontend(s, [&](std::size_t k) { return s.frames[k].image; }, &picture);
  INFO("median tracking error " << e.median_error << " px, median track length " << e.median_length << " frames, "
                                << e.persistent << " persistent, median depth error " << 100 * e.median_depth_error << " %");
  CHECK(e.median_error < 0.3);
  CHECK(e.median_length >= 8);  // a third of a second at 24 Hz
  CHECK(e.persistent >= 20);
  CHECK(e.median_depth_error < 0.02);
  if (const char* dir = std::getenv("EFIO_PICTURES")) efio::image::writePng(std::string(dir) + "/tracks_frames.png", picture);
}

TEST_CASE("with the rotation alone known (before an initialisation) the frontend follows the tracks and triangulates none", "[frontend][sim]") {
  // The estimator's poses before its first state: the body's true rotation and no
  // translation, so the camera centres differ by the rotated lever arm alone. Any point
  // triangulated from them is made up, and a later frame drops its track as off its
  // landmark; an initialisation in motion needs exactly those tracks.
  const Sequence& s = sequence();
  const efio::SE3 T_B_C = efio::sim::SimParams{}.rig.camera(efio::camera::kStandardCamera).T_B_C;
  efio::features::FrontendParams p;
  p.triangulation.max_angular_error = 0.01;  // as loose as the estimator's
  p.triangulation.min_conditioning = 5e-5;
  const auto run = [&](efio::features::PoseKnowledge knowledge) {
    Frontend<FastGridDetector, PyramidalKlt> frontend(s.sim->renderer().camera(), {}, {}, p);
    std::size_t triangulated = 0, dropped = 0, observations = 0;
    for (std::size_t k = 0; k < s.frames.size(); ++k) {
      const efio::SE3 T_W_B = s.sim->cameraPose(s.frames[k].t) * T_B_C.inverse();
      const efio::SE3 provisional = efio::SE3(T_W_B.so3(), Eigen::Vector3d::Zero()) * T_B_C;
      const auto& stats = frontend.process(k, s.frames[k].image, provisional, {}, knowledge);
      triangulated += stats.triangulated;
      dropped += stats.dropped;
      observations += stats.tracked;
    }
    return std::tuple{triangulated, dropped, observations};
  };
  const auto [triangulated, dropped, observations] = run(efio::features::PoseKnowledge::RotationOnly);
  const auto [made_up, dropped_full, observations_full] = run(efio::features::PoseKnowledge::Full);
  INFO("rotation only: " << triangulated << " triangulated, " << dropped << " dropped, " << observations << " observations; as if full: "
                         << made_up << " triangulated, " << dropped_full << " dropped, " << observations_full << " observations");
  CHECK(triangulated == 0);
  CHECK(dropped == 0);
  CHECK(made_up > 0);  // what it avoids: points from rays that share (nearly) one centre
  CHECK(observations >= observations_full);
}

TEST_CASE("frontend on motion-compensated event frames: sub-0.7 px tracks", "[frontend][sim]") {
  const Sequence& s = sequence();
  const auto& cam = s.sim->renderer().camera();
  efio::events::EventFrameRenderer renderer(cam);
  const efio::events::FixedCountWindow window({15000});
  cv::Mat picture;
  const Evaluation e = runFrontend(
      s,
      [&](std::size_t k) {
        const efio::Timestamp t = s.frames[k].t;
        efio::events::MedianLandmarkDepth median;
        median.update(efio::test::depthLandmarks(*s.sim, t), 240, 180);
        cv::Mat frame, image;
        renderer.renderFast(window.select(s.events, t), TrueMotion{s.sim.get(), t}, median.inverseDepth(), frame);
        efio::events::toImage8(frame, image);
        return image;
      },
      &picture);
  INFO("median tracking error " << e.median_error << " px, median track length " << e.median_length << " frames, "
                                << e.persistent << " persistent");
  CHECK(e.median_error < 0.7);
  CHECK(e.median_length >= 3);  // event frames differ window to window: tracks are shorter
  if (const char* dir = std::getenv("EFIO_PICTURES")) efio::image::writePng(std::string(dir) + "/tracks_events.png", picture);
}

TEST_CASE("the KLT on images prepared once gives OpenCV's own result on the plain images, bit for bit", "[frontend][sim]") {
  const Sequence& s = sequence();
  const PyramidalKlt klt;
  const auto& p = klt.params();
  std::size_t compared = 0;
  for (std::size_t k : {10u, 30u, 50u}) {
    const cv::Mat& prev = s.frames[k].image;
    const cv::Mat& next = s.frames[k + 2].image;
    std::vector<Eigen::Vector2f> corners;
    FastGridDetector{}.detect(prev, {}, corners);
    REQUIRE(corners.size() >= 20);
    // OpenCV building the pyramids itself, forward and backward.
    std::vector<cv::Point2f> p0, p1, back;
    for (const auto& c : corners) p0.emplace_back(c.x(), c.y());
    std::vector<unsigned char> st1, st2;
    std::vector<float> err;
    const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, p.iterations, p.epsilon);
    cv::calcOpticalFlowPyrLK(prev, next, p0, p1, st1, err, cv::Size(p.patch, p.patch), p.levels - 1, term);
    back = p0;
    cv::calcOpticalFlowPyrLK(next, prev, p1, back, st2, err, cv::Size(p.patch, p.patch), p.levels - 1, term,
                             cv::OPTFLOW_USE_INITIAL_FLOW);
    // The tracker on prepared images, reused for a second pair as the frontend does.
    PyramidalKlt::Prepared a, b;
    klt.prepare(s.frames[k + 1].image, a);
    klt.prepare(prev, a);
    klt.prepare(next, b);
    std::vector<Eigen::Vector2f> to;
    std::vector<bool> ok;
    klt.track(a, b, corners, to, ok);
    REQUIRE(to.size() == corners.size());
    for (std::size_t i = 0; i < corners.size(); ++i) {
      CHECK(to[i].x() == p1[i].x);
      CHECK(to[i].y() == p1[i].y);
      const bool inside = p1[i].x >= p.border && p1[i].y >= p.border && p1[i].x < prev.cols - p.border && p1[i].y < prev.rows - p.border;
      const bool agrees = std::hypot(back[i].x - p0[i].x, back[i].y - p0[i].y) <= p.max_forward_backward;
      CHECK(ok[i] == (st1[i] && st2[i] && inside && agrees));
      compared += ok[i];
    }
  }
  CHECK(compared >= 60);
}

TEST_CASE("2-point RANSAC with the known rotation removes injected outliers and keeps inliers", "[frontend]") {
  std::mt19937_64 rng(9);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  const efio::SE3 T_2_1(efio::SO3::exp(Eigen::Vector3d(0.02, -0.05, 0.01)), Eigen::Vector3d(0.1, 0.02, 0.03));
  std::vector<Eigen::Vector3d> f1, f2;
  std::vector<bool> is_outlier;
  for (int i = 0; i < 240; ++i) {
    const Eigen::Vector3d p1 = (1.0 + 2.0 * std::abs(n(rng))) * Eigen::Vector3d(u(rng), u(rng), 1.0);
    Eigen::Vector3d p2 = T_2_1 * p1;
    const bool outlier = i % 6 == 0;  // 40 outliers: mismatched to a random point of the image
    if (outlier) p2 = Eigen::Vector3d(u(rng), u(rng), 1.0);
    // 0.3 px of tracking noise on each image (f = 200 px)
    const Eigen::Vector3d noise1(n(rng) * 0.3 / 200, n(rng) * 0.3 / 200, 0), noise2(n(rng) * 0.3 / 200, n(rng) * 0.3 / 200, 0);
    f1.push_back(p1 / p1.z() + noise1);
    f2.push_back(p2 / p2.z() + noise2);
    is_outlier.push_back(outlier);
  }
  std::vector<bool> inlier;
  efio::geometry::translationRansac(T_2_1.so3(), f1, f2, inlier);
  std::size_t removed = 0, kept = 0, outliers = 0;
  for (std::size_t i = 0; i < f1.size(); ++i) {
    outliers += is_outlier[i];
    removed += is_outlier[i] && !inlier[i];
    kept += !is_outlier[i] && inlier[i];
  }
  INFO("removed " << removed << "/" << outliers << " outliers, kept " << kept << "/" << f1.size() - outliers << " inliers");
  CHECK(removed >= 0.95 * outliers);
  CHECK(kept >= 0.95 * (f1.size() - outliers));
  // Pure rotation: nothing is rejected.
  std::vector<Eigen::Vector3d> g2;
  for (const auto& f : f1) g2.push_back(T_2_1.so3() * f);
  CHECK(efio::geometry::translationRansac(T_2_1.so3(), f1, g2, inlier) == f1.size());
}

TEST_CASE("the detector spreads features over the buckets, and black or textureless frames give none", "[frontend][sim]") {
  const Sequence& s = sequence();
  const FastGridDetector detector;
  std::vector<Eigen::Vector2f> out;
  detector.detect(s.frames.back().image, {}, out);
  REQUIRE(out.size() > 20);
  std::map<int, int> per_bucket;
  for (const auto& p : out) {
    ++per_bucket[static_cast<int>(p.y()) / 32 * 8 + static_cast<int>(p.x()) / 32];
    CHECK(p.x() >= 12);
    CHECK(p.y() >= 12);
  }
  int most = 0;
  for (const auto& [cell, count] : per_bucket) most = std::max(most, count);
  CHECK(most <= 2);
  CHECK(per_bucket.size() * 2 >= out.size());
  // Detection only where nothing is tracked.
  std::vector<Eigen::Vector2f> more;
  detector.detect(s.frames.back().image, out, more);
  for (const auto& p : more)
    for (const auto& q : out) CHECK((static_cast<int>(p.y()) / 32 != static_cast<int>(q.y()) / 32 || static_cast<int>(p.x()) / 32 != static_cast<int>(q.x()) / 32));

  Frontend<FastGridDetector, PyramidalKlt> frontend(s.sim->renderer().camera());
  const cv::Mat black(180, 240, CV_8UC1, cv::Scalar(0)), grey(180, 240, CV_8UC1, cv::Scalar(128));
  frontend.process(0, s.frames[20].image, s.sim->cameraPose(s.frames[20].t));
  REQUIRE(!frontend.tracks().empty());
  frontend.process(1, black, s.sim->cameraPose(s.frames[21].t));
  CHECK(frontend.tracks().empty());
  frontend.process(2, grey, s.sim->cameraPose(s.frames[22].t));
  CHECK(frontend.tracks().empty());
}

TEST_CASE("keyframes: on lost tracks or large parallax", "[frontend]") {
  const efio::features::KeyframeSelector k;
  CHECK(k.isKeyframe(0, 0, 0.0));
  CHECK_FALSE(k.isKeyframe(90, 100, 5.0));
  CHECK(k.isKeyframe(50, 100, 5.0));
  CHECK(k.isKeyframe(90, 100, 20.0));
  // A slow motion: 6 px of parallax is enough once 24 frames passed without a keyframe.
  CHECK_FALSE(k.isKeyframe(90, 100, 6.0, 23));
  CHECK(k.isKeyframe(90, 100, 6.0, 24));
  CHECK_FALSE(k.isKeyframe(90, 100, 4.0, 100));  // a hover: never
}

TEST_CASE("keyframes: the frame before a loss of the tracks is kept", "[frontend]") {
  const efio::features::KeyframeSelector k;  // below a third of the frame before's, from 20 on
  CHECK(k.keepPrevious(160, 0));
  CHECK(k.keepPrevious(160, 53));
  CHECK_FALSE(k.keepPrevious(160, 54));
  CHECK_FALSE(k.keepPrevious(160, 160));
  CHECK(k.keepPrevious(20, 6));
  CHECK_FALSE(k.keepPrevious(19, 0));  // too few to matter
}

TEST_CASE("the interpolated rotation warp matches the exact per-pixel map within 0.05 px", "[frontend]") {
  const efio::camera::Camera camera = efio::sim::SimParams{}.rig.camera(0).camera;  // the DAVIS 240C's lens
  efio::features::RotationWarp warp(camera);
  const cv::Mat image(camera.height(), camera.width(), CV_8U, cv::Scalar(0));
  for (const Eigen::Vector3d& axis : {Eigen::Vector3d(0.1, 0, 0), Eigen::Vector3d(0, -0.07, 0.07), Eigen::Vector3d(0.02, 0.05, -0.08)}) {
    const efio::SO3 R = efio::SO3::exp(axis);
    warp.apply(image, R);
    double worst = 0;
    int compared = 0;
    for (int v = 0; v < camera.height(); ++v)
      for (int u = 0; u < camera.width(); ++u) {
        const auto exact = camera.project(R * camera.backProject(Eigen::Vector2d(u, v)));
        REQUIRE(exact);
        const Eigen::Vector2d got(warp.mapX().at<float>(v, u), warp.mapY().at<float>(v, u));
        if (!camera.isInside(*exact)) continue;  // black either way
        worst = std::max(worst, (got - *exact).norm());
        ++compared;
      }
    INFO("rotation " << axis.transpose() << ": worst map error " << worst << " px over " << compared << " pixels");
    CHECK(compared > camera.width() * camera.height() / 2);
    CHECK(worst < 0.05);
  }
}
