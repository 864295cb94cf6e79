// The frontend's per-frame budget, stage by stage (docs/performance.md): FAST detection in
// buckets, an anchor's rotation pre-warp, an image's KLT pyramid, the forward-backward KLT
// of a frame's tracks, and the whole Frontend::process over a sequence, on standard frames
// and on event-frame-like edge images. The scene is a textured plane 2 m away seen by the
// DAVIS 240C (its radtan lens) in hand-held motion at 24 Hz, rendered here: no simulator and
// no Ceres, so the same program builds and runs for aarch64 (scripts/aarch64.sh).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "efio/camera/davis_ijrr17.hpp"
#include "efio/estimator/frontend_defaults.hpp"
#include "efio/features/detector.hpp"
#include "efio/features/frontend.hpp"
#include "efio/features/rotation_warp.hpp"
#include "efio/features/tracker.hpp"

namespace {

using efio::SE3;
using efio::SO3;
using efio::features::FastGridDetector;
using efio::features::PyramidalKlt;

constexpr int kFrames = 96;          // 4 s at 24 Hz
constexpr double kFrameRate = 24.0;  // Hz
constexpr double kPlaneZ = 2.0;      // m, the textured plane z = 2 in the world
constexpr double kTexturePerMetre = 400.0;

// A poster: grey rectangles and discs on a mid-grey ground, slightly blurred (3 x 2.25 m).
cv::Mat poster() {
  cv::Mat t(900, 1200, CV_8UC1, cv::Scalar(128));
  std::mt19937 rng(11);
  for (int i = 0; i < 900; ++i) {
    const cv::Point c(static_cast<int>(rng() % 1200), static_cast<int>(rng() % 900));
    const cv::Scalar grey(static_cast<double>(rng() % 256));
    if (i % 2) cv::circle(t, c, 4 + static_cast<int>(rng() % 22), grey, cv::FILLED, cv::LINE_AA);
    else cv::rectangle(t, c, c + cv::Point(6 + static_cast<int>(rng() % 40), 6 + static_cast<int>(rng() % 40)), grey, cv::FILLED);
  }
  cv::GaussianBlur(t, t, cv::Size(0, 0), 1.5);
  return t;
}

// Hand-held motion in front of the plane: ±10 cm, ±0.08 rad, a few tenths of a hertz.
SE3 cameraPose(double t) {
  constexpr double kTwoPi = 6.283185307179586;
  const Eigen::Vector3d p(0.10 * std::sin(kTwoPi * 0.5 * t), 0.05 * std::sin(kTwoPi * 0.7 * t), 0.05 * std::sin(kTwoPi * 0.3 * t));
  const Eigen::Vector3d w(0.05 * std::sin(kTwoPi * 0.4 * t), 0.08 * std::sin(kTwoPi * 0.6 * t), 0.03 * std::sin(kTwoPi * 0.5 * t));
  return SE3(SO3::exp(w), p);
}

struct Sequence {
  efio::camera::Camera camera = efio::camera::davisIjrr17();
  std::vector<SE3> poses;
  std::vector<cv::Mat> frames, edges;  // a standard frame, and an event-frame-like image

  Sequence() {
    const cv::Mat texture = poster();
    std::vector<Eigen::Vector3d> rays;  // each pixel's bearing, through the lens
    for (int v = 0; v < camera.height(); ++v)
      for (int u = 0; u < camera.width(); ++u) rays.push_back(camera.backProject(Eigen::Vector2d(u, v)));
    const auto render = [&](const SE3& T_W_C) {
      cv::Mat map_x(camera.height(), camera.width(), CV_32F), map_y(camera.height(), camera.width(), CV_32F), image;
      for (int v = 0, i = 0; v < camera.height(); ++v)
        for (int u = 0; u < camera.width(); ++u, ++i) {
          const Eigen::Vector3d d = T_W_C.so3() * rays[static_cast<std::size_t>(i)];
          const Eigen::Vector3d X = T_W_C.translation() + (kPlaneZ - T_W_C.translation().z()) / d.z() * d;
          map_x.at<float>(v, u) = static_cast<float>((X.x() + 1.5) * kTexturePerMetre);
          map_y.at<float>(v, u) = static_cast<float>((X.y() + 1.125) * kTexturePerMetre);
        }
      cv::remap(texture, image, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
      return image;
    };
    for (int k = 0; k < kFrames; ++k) {
      const double t = k / kFrameRate;
      poses.push_back(cameraPose(t));
      frames.push_back(render(poses.back()));
      // What an event frame shows: where the brightness changed over the last 5 ms.
      cv::Mat before = render(cameraPose(t - 0.005)), edge;
      cv::absdiff(frames.back(), before, edge);
      edge.convertTo(edge, CV_8U, 4.0);
      edges.push_back(edge);
    }
  }
  const std::vector<cv::Mat>& images(bool events) const { return events ? edges : frames; }
};

const Sequence& sequence() {
  static const Sequence s;
  return s;
}

// range(0): 0 standard frames, 1 event-frame-like images.
void BM_FastGridDetect(benchmark::State& state) {
  const cv::Mat& image = sequence().images(state.range(0) == 1)[10];
  const FastGridDetector detector;
  std::vector<Eigen::Vector2f> corners;
  for (auto _ : state) {
    corners.clear();
    detector.detect(image, {}, corners);
    benchmark::DoNotOptimize(corners.data());
  }
  state.counters["corners"] = static_cast<double>(corners.size());
}

void BM_RotationWarp(benchmark::State& state) {
  const Sequence& s = sequence();
  efio::features::RotationWarp warp(s.camera);
  const SO3 R = s.poses[13].so3().inverse() * s.poses[10].so3();  // three frames apart
  for (auto _ : state) benchmark::DoNotOptimize(warp.apply(s.frames[10], R).data);
}

void BM_KltPyramid(benchmark::State& state) {
  const cv::Mat& image = sequence().frames[10];
  const PyramidalKlt klt;
  PyramidalKlt::Prepared pyramid;
  for (auto _ : state) {
    klt.prepare(image, pyramid);
    benchmark::DoNotOptimize(pyramid.data());
  }
}

// The corners of one image tracked into the next (forward and back), from their own
// position as the guess; the pyramids prepared beforehand, as the frontend has them.
void BM_KltTrack(benchmark::State& state) {
  const auto& images = sequence().images(state.range(0) == 1);
  const PyramidalKlt klt;
  PyramidalKlt::Prepared a, b;
  klt.prepare(images[10], a);
  klt.prepare(images[11], b);
  std::vector<Eigen::Vector2f> from, to;
  FastGridDetector().detect(images[10], {}, from);
  std::vector<bool> ok;
  for (auto _ : state) {
    to = from;
    klt.track(a, b, from, to, ok);
    benchmark::DoNotOptimize(to.data());
  }
  state.counters["tracks"] = static_cast<double>(from.size());
  state.counters["tracked"] = static_cast<double>(std::count(ok.begin(), ok.end(), true));
}

// The whole frontend as the estimator runs it, on the sequence's true poses: per frame
// (items), with the tracks it keeps on average.
void BM_FrontendSequence(benchmark::State& state) {
  const Sequence& s = sequence();
  const auto& images = s.images(state.range(0) == 1);
  double tracks = 0;
  for (auto _ : state) {
    efio::features::Frontend<FastGridDetector, PyramidalKlt> frontend(s.camera, {}, {}, efio::estimator::estimatorFrontendDefaults());
    tracks = 0;
    for (std::size_t k = 0; k < images.size(); ++k) tracks += static_cast<double>(frontend.process(k, images[k], s.poses[k]).tracked);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * kFrames);
  state.counters["tracks_per_frame"] = tracks / kFrames;
}

}  // namespace

BENCHMARK(BM_FastGridDetect)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RotationWarp)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_KltPyramid)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_KltTrack)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FrontendSequence)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) {
  // As efio's programs run OpenCV (examples/common/process.hpp): without its worker threads,
  // which split these small images' work and spin between calls (under qemu-user they
  // crawl: a GaussianBlur of the poster took over a minute).
  cv::setNumThreads(0);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
