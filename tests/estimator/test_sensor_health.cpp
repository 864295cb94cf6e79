// SensorHealth: the usable area of a frame, the agreement of tracks with the IMU
// prediction, the main sensor's hysteresis, the sensor weights and the lost verdict.
#include "efio/estimator/sensor_health.hpp"

#include <catch2/catch.hpp>

#include "efio/camera/camera.hpp"
#include "efio/features/frontend.hpp"

using efio::estimator::SensorHealth;
using efio::estimator::SensorHealthParams;
using efio::estimator::Verdict;

namespace {

// A textured image: values 60..190, never clipped, never dark.
cv::Mat texture(int w = 240, int h = 180) {
  cv::Mat img(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(125 + 65 * std::sin(0.3 * x) * std::cos(0.2 * y));
  return img;
}

// What SensorHealth::observeTracks reads of a frontend.
struct FakeFrontend {
  efio::camera::Camera cam{240, 180, 200, 200, 120, 90};
  std::vector<efio::features::Track> list;
  const std::vector<efio::features::Track>& tracks() const { return list; }
  const efio::camera::Camera& camera() const { return cam; }
  // A persistent track at px whose landmark (depth 2 m, identity pose) projects `off` px to the right of it.
  void add(std::size_t frame, Eigen::Vector2f px, double off, bool persistent = true) {
    efio::features::Track t;
    t.id = list.size();
    t.px = px;
    t.history.push_back({frame, px});
    t.persistent = persistent;
    t.p_W = 2.0 * cam.backProject(Eigen::Vector2d(px.x() + off, px.y()));
    t.p_W /= t.p_W.z() / 2.0;
    list.push_back(t);
  }
};

}  // namespace

TEST_CASE("the usable area excludes clipped and near-black pixels and the patch around them", "[estimator][health]") {
  cv::Mat img = texture();
  img.colRange(160, 240).setTo(255);  // the right third saturated
  cv::Mat usable;
  const efio::features::UsableAreaParams p;  // margin 12
  const double f = efio::features::usableArea(img, usable, p);
  // Columns 0..147 are usable (148 is 12 px from the first clipped column, 160).
  CHECK(f == Approx(148.0 / 240.0).epsilon(1e-12));
  CHECK(usable.at<std::uint8_t>(90, 147) == 255);
  CHECK(usable.at<std::uint8_t>(90, 148) == 0);
  img.rowRange(0, 60).setTo(3);  // and the top third black: noise, but near the texture
  // Lit (over 3x3) from row 61; black rows 37..59 are within 24 px of it, so a patch (12 px)
  // may reach row 37: from row 49 on, and 12 px off the clipped columns as before.
  CHECK(efio::features::usableArea(img, usable, p) == Approx((148.0 / 240.0) * (180.0 - 49) / 180.0).epsilon(1e-12));
  CHECK(usable.at<std::uint8_t>(49, 90) == 255);
  CHECK(usable.at<std::uint8_t>(48, 90) == 0);
  CHECK(efio::features::usableArea(texture(), usable, p) == 1.0);
  // Dim all over (the lights out): nothing is lit, so every near-black pixel is noise.
  cv::Mat dim(180, 240, CV_8UC1);
  cv::randu(dim, 0, p.edge_dn);  // 0..23
  CHECK(efio::features::usableArea(dim, usable, p) == 0.0);
  cv::Mat hot(180, 240, CV_8UC1, cv::Scalar(3));
  hot.at<std::uint8_t>(90, 120) = 200;  // a hot pixel in the dark is no lit area
  CHECK(efio::features::usableArea(hot, usable, p) == 0.0);
  // A black square on grey: lit from 2 px off it (the 3x3 min), so its pixels up to 24 px
  // further (rows 50..72 on the top side) are not noise, and a patch may be centred 11 px
  // into it: its corner is usable.
  cv::Mat square(180, 240, CV_8UC1, cv::Scalar(70));
  square(cv::Rect(80, 50, 60, 60)).setTo(2);  // columns 80..139, rows 50..109
  efio::features::usableArea(square, usable, p);
  CHECK(usable.at<std::uint8_t>(50, 80) == 255);  // the corner
  CHECK(usable.at<std::uint8_t>(60, 90) == 255);  // its patch reaches (72, 102), not noise
  CHECK(usable.at<std::uint8_t>(61, 91) == 0);    // its patch reaches (73, 103), noise
  efio::features::UsableAreaParams unlit = p;  // nothing counts as lit: every near-black pixel is noise
  unlit.edge_dn = 256;
  efio::features::usableArea(square, usable, unlit);
  CHECK(usable.at<std::uint8_t>(50 - 12, 80) == 0);
  CHECK(usable.at<std::uint8_t>(50 - 13, 80) == 255);

  SensorHealth health;
  health.beginFrame();
  cv::Mat black(180, 240, CV_8UC1, cv::Scalar(2));
  CHECK_FALSE(health.assessFrame(black, usable));
  CHECK(health.sensor(SensorHealth::kFrames).usable == 0.0);
  CHECK(health.assessFrame(texture(), usable));
}

TEST_CASE("the frontend detects and tracks nothing where the frame is not usable", "[estimator][health]") {
  cv::Mat img(180, 240, CV_8UC1);
  cv::randu(img, 0, 200);
  cv::GaussianBlur(img, img, cv::Size(3, 3), 0);
  img.colRange(160, 240).setTo(255);
  cv::Mat usable;
  efio::features::usableArea(img, usable);
  const efio::camera::Camera cam(240, 180, 200, 200, 120, 90);
  efio::features::Frontend<efio::features::FastGridDetector, efio::features::PyramidalKlt> masked(cam), plain(cam);
  masked.process(0, img, efio::SE3(), usable);
  plain.process(0, img, efio::SE3());
  REQUIRE(masked.tracks().size() > 20);
  for (const auto& t : masked.tracks()) CHECK(t.px.x() < 148.0f);
  // Without the mask the border of the clipped region is full of corners.
  CHECK(std::any_of(plain.tracks().begin(), plain.tracks().end(), [](const auto& t) { return t.px.x() > 150.0f; }));
}

TEST_CASE("tracks agree with the prediction by their median distance to their landmarks", "[estimator][health]") {
  FakeFrontend f;
  for (int i = 0; i < 9; ++i) f.add(5, Eigen::Vector2f(40.0f + 15.0f * static_cast<float>(i), 90.0f), i < 6 ? 0.5 : 10.0);
  f.add(5, Eigen::Vector2f(30, 30), 0.0, false);  // a candidate: counted, not measured
  f.add(4, Eigen::Vector2f(50, 50), 0.0);          // not seen in frame 5
  SensorHealth health;
  health.beginFrame();
  health.observeTracks(SensorHealth::kEvents, f, 5, efio::SE3());
  const auto& s = health.sensor(SensorHealth::kEvents);
  CHECK(s.tracked);
  CHECK(s.tracks == 10);
  CHECK(s.persistent == 9);
  CHECK(s.agreeing == 6);
  CHECK(s.prediction_px == Approx(0.5).epsilon(1e-3));
  CHECK(s.sigma_scale == 1.0);

  FakeFrontend bad;  // every landmark 3 px off: σ scaled by 3 (reference 1 px)
  for (int i = 0; i < 9; ++i) bad.add(5, Eigen::Vector2f(40.0f + 15.0f * static_cast<float>(i), 90.0f), 3.0);
  health.observeTracks(SensorHealth::kFrames, bad, 5, efio::SE3());
  CHECK(health.sensor(SensorHealth::kFrames).agreeing == 0);
  CHECK(health.sensor(SensorHealth::kFrames).sigma_scale == Approx(3.0).epsilon(1e-3));
}

TEST_CASE("the frames are the main sensor unless they fail and the events do clearly better, or they hardly track", "[estimator][health]") {
  SensorHealth health;
  CHECK(health.chooseMain(true, false) == SensorHealth::kEvents);
  CHECK(health.chooseMain(false, true) == SensorHealth::kFrames);
  const auto frame = [&](int events_agreeing, int frames_agreeing) {
    FakeFrontend e, f;
    for (int i = 0; i < events_agreeing; ++i) e.add(1, Eigen::Vector2f(20.0f + 2.0f * static_cast<float>(i), 60.0f), 0.0);
    for (int i = 0; i < frames_agreeing; ++i) f.add(1, Eigen::Vector2f(20.0f + 2.0f * static_cast<float>(i), 60.0f), 0.0);
    health.beginFrame();
    health.observeTracks(SensorHealth::kEvents, e, 1, efio::SE3());
    health.observeTracks(SensorHealth::kFrames, f, 1, efio::SE3());
    return health.chooseMain(true, true);
  };
  // Here every track agrees: a score of 1.1 per track (agreeing + a tenth of all).
  CHECK(frame(80, 20) == SensorHealth::kFrames);  // frames score 22 >= 20: they stay main
  CHECK(frame(80, 17) == SensorHealth::kEvents);  // 18.7 < 20, and the events score 88 > 1.5 x 18.7
  CHECK(frame(80, 30) == SensorHealth::kEvents);  // 33 < 2 x 20 and < 88: the events stay
  CHECK(frame(80, 39) == SensorHealth::kEvents);  // 39 agreeing < 2 x 20, 42.9 < 88
  CHECK(frame(80, 40) == SensorHealth::kFrames);  // 40 agreeing: back to the frames
  CHECK(frame(12, 10) == SensorHealth::kFrames);  // both weak: the events have fewer than 20 agreeing
  CHECK(frame(30, 5) == SensorHealth::kEvents);
  CHECK(frame(3, 5) == SensorHealth::kFrames);    // the frames score more again

  // Before any landmark: tracks without one (a start, a hover).
  const auto untracked = [&](int events_tracks, int frames_tracks) {
    FakeFrontend e, f;
    for (int i = 0; i < events_tracks; ++i) e.add(2, Eigen::Vector2f(20.0f + 2.0f * static_cast<float>(i), 60.0f), 0.0, false);
    for (int i = 0; i < frames_tracks; ++i) f.add(2, Eigen::Vector2f(20.0f + 2.0f * static_cast<float>(i), 60.0f), 0.0, false);
    health.beginFrame();
    health.observeTracks(SensorHealth::kEvents, e, 2, efio::SE3());
    health.observeTracks(SensorHealth::kFrames, f, 2, efio::SE3());
    return health.chooseMain(true, true);
  };
  CHECK(untracked(10, 80) == SensorHealth::kFrames);  // a hover: few events, the frames stay main
  CHECK(untracked(90, 20) == SensorHealth::kFrames);  // frames with 20 tracks still see
  CHECK(untracked(19, 2) == SensorHealth::kFrames);   // neither tracks: no reason to switch
  CHECK(untracked(90, 1) == SensorHealth::kEvents);   // frames that hardly track give way
  CHECK(untracked(90, 15) == SensorHealth::kEvents);  // and do not get it back by score (1.5 < 9)
  CHECK(untracked(5, 15) == SensorHealth::kFrames);   // until they score more than the events
}

TEST_CASE("the estimate is lost when the IMU residuals stay far beyond their noise", "[estimator][health]") {
  SensorHealthParams p;
  p.lost_frames = 5;
  p.lost_imu_chi2 = 100;
  SensorHealth health(p);
  efio::backend::OptimizationReport r;
  r.newest = {40, 60};  // seeing well: never blind here
  for (double chi2 : {12.0, 20.0, 500.0, 15.0, 9.0, 600.0, 14.0, 700.0}) {  // spikes among normal values: healthy
    r.imu_chi2 = chi2;
    CHECK(health.afterOptimization(r) == Verdict::Healthy);
  }
  r.imu_chi2 = 800;  // the last 5: 9, 600, 14, 700, 800, median 600
  CHECK(health.afterOptimization(r) == Verdict::Lost);
  health.restart();
  CHECK(health.afterOptimization(r) == Verdict::Healthy);  // too few frames since the restart to tell
  r.imu_chi2 = -1;  // no IMU factor: nothing to judge
  for (int i = 0; i < 10; ++i) CHECK(health.afterOptimization(r) == Verdict::Healthy);
}

TEST_CASE("an estimate without visual residuals for too long is blind", "[estimator][health]") {
  SensorHealthParams p;
  p.max_blind_frames = 3;
  SensorHealth health(p);
  efio::backend::OptimizationReport r;
  r.imu_chi2 = 15;
  r.residuals = {40, 90};  // the window's older frames keep theirs
  r.newest = {4, 5};       // 9 of the newest frame < min_visual 10
  for (int i = 0; i < 3; ++i) CHECK(health.afterOptimization(r) == Verdict::Healthy);
  CHECK(health.afterOptimization(r) == Verdict::Blind);
  r.newest = {4, 6};  // 10: it sees again
  CHECK(health.afterOptimization(r) == Verdict::Healthy);
  r.newest = {0, 0};  // nothing, but held by the still or hold prior: never blind
  for (int i = 0; i < 10; ++i) CHECK(health.afterOptimization(r, true) == Verdict::Healthy);
  // A restart forgets the blind frames before it: the new window starts seeing afresh.
  for (int i = 0; i < 3; ++i) CHECK(health.afterOptimization(r) == Verdict::Healthy);
  health.restart();
  for (int i = 0; i < 3; ++i) CHECK(health.afterOptimization(r) == Verdict::Healthy);
  CHECK(health.afterOptimization(r) == Verdict::Blind);
}

TEST_CASE("an estimate blind while a sensor tracks on is adrift", "[estimator][health]") {
  SensorHealthParams p;
  p.max_blind_frames = 3;
  p.max_adrift_frames = 5;  // new_view_min_tracks 20
  SensorHealth health(p);
  efio::backend::OptimizationReport r;
  r.imu_chi2 = 15;
  r.newest = {4, 5};  // blind
  // One frame: `n` event tracks, the frames tracking nothing.
  const auto frame = [&](int n, bool held = false) {
    health.beginFrame();
    FakeFrontend f;
    for (int i = 0; i < n; ++i) f.add(1, Eigen::Vector2f(20.0f + 5.0f * static_cast<float>(i), 90.0f), 30.0);
    health.observeTracks(SensorHealth::kEvents, f, 1, efio::SE3());
    return health.afterOptimization(r, held);
  };
  for (int i = 0; i < 3; ++i) CHECK(frame(25) == Verdict::Healthy);
  CHECK(frame(25) == Verdict::Blind);
  CHECK(frame(25) == Verdict::Adrift);  // the 5th blind frame with 25 tracks
  health.restart();
  // 19 tracks (a dark scene, a blank wall): blind for as long as it lasts, never adrift.
  for (int i = 0; i < 3; ++i) CHECK(frame(19) == Verdict::Healthy);
  for (int i = 0; i < 20; ++i) CHECK(frame(19) == Verdict::Blind);
  // The tracks come back: adrift only after 5 such frames in a row.
  for (int i = 0; i < 4; ++i) CHECK(frame(20) == Verdict::Blind);
  CHECK(frame(19) == Verdict::Blind);
  for (int i = 0; i < 4; ++i) CHECK(frame(20) == Verdict::Blind);
  CHECK(frame(20) == Verdict::Adrift);
  // Held by the still or hold prior: neither blind nor adrift.
  health.restart();
  for (int i = 0; i < 20; ++i) CHECK(frame(40, true) == Verdict::Healthy);
}

TEST_CASE("a new view: every sensor's tracks end at once, on consecutive fresh frames", "[estimator][health]") {
  // Tracks 0..n-1 seen in `frame`; the first `continued` of them also in the frame before.
  const auto tracks = [](std::size_t frame, int n, int continued) {
    FakeFrontend f;
    for (int i = 0; i < n; ++i) {
      f.add(frame, Eigen::Vector2f(20.0f + 5.0f * static_cast<float>(i % 40), 20.0f + 10.0f * static_cast<float>(i / 40)), 0.0);
      if (i < continued) f.list.back().history.insert(f.list.back().history.begin(), {frame - 1, f.list.back().px});
    }
    return f;
  };
  constexpr efio::Timestamp kFrame = 41'666'667;
  // Frame 1 of each sensor, then frame 2 with `events` and `frames` of their 40 tracks
  // continued; the event window of `span1` then `span2` s.
  const auto judge = [&](int events, int frames, double span1 = 0.02, double span2 = 0.02, bool frames_at_1 = true) {
    SensorHealth health;
    health.beginFrame();
    health.observeTracks(SensorHealth::kEvents, tracks(1, 40, 0), 1, efio::SE3(), span1, kFrame);
    if (frames_at_1) health.observeTracks(SensorHealth::kFrames, tracks(1, 40, 0), 1, efio::SE3());
    health.beginFrame();
    health.observeTracks(SensorHealth::kEvents, tracks(2, 40, events), 2, efio::SE3(), span2, 2 * kFrame);
    health.observeTracks(SensorHealth::kFrames, tracks(2, 40, frames), 2, efio::SE3());
    CHECK(health.sensor(SensorHealth::kEvents).before == 40);
    CHECK(health.sensor(SensorHealth::kEvents).continued == static_cast<std::size_t>(events));
    return health.newView(true, true);
  };
  CHECK(judge(3, 3));         // 3 of 40 < 10 % on both
  CHECK_FALSE(judge(4, 3));   // 10 % of the events went on
  CHECK_FALSE(judge(3, 20));  // the frames went on: fast motion, a blurred event frame
  // The event window grew by 0.02 s, 0.48 of the time since the frame before: it fell
  // behind (a camera that stopped), so it shows the old view and the frames decide.
  CHECK(judge(40, 3, 0.02, 0.04));
  CHECK_FALSE(judge(40, 3, 0.02, 0.03));  // grew by 0.24 of it: the events still count
  // The frames not tracked the frame before (black, then the lights come on and every
  // event track ends in the flood of events): nothing confirms it.
  CHECK_FALSE(judge(0, 0, 0.02, 0.02, false));
  SensorHealth fresh;  // nothing before: no verdict
  fresh.beginFrame();
  fresh.observeTracks(SensorHealth::kFrames, tracks(2, 40, 0), 2, efio::SE3());
  CHECK_FALSE(fresh.newView(false, true));
  SensorHealth frames_only;  // a configuration without events: the frames judge alone
  frames_only.beginFrame();
  frames_only.observeTracks(SensorHealth::kFrames, tracks(1, 40, 0), 1, efio::SE3());
  frames_only.beginFrame();
  frames_only.observeTracks(SensorHealth::kFrames, tracks(2, 40, 2), 2, efio::SE3());
  CHECK(frames_only.newView(false, true));
  CHECK_FALSE(frames_only.newView(true, true));  // with events in the configuration, they must confirm
}

TEST_CASE("the estimate disowns its landmarks: tracks go on but hardly any agrees, after most did", "[estimator][health]") {
  // One frame of each sensor: 40 tracks, the first `agree` of them on their landmarks, the
  // others 10 px off.
  const auto frame = [](SensorHealth& health, std::size_t k, int events_agree, int frames_agree, bool with_frames = true,
                        bool probation = false) {
    health.beginFrame();
    for (int s = 0; s < 2; ++s) {
      if (s == SensorHealth::kFrames && !with_frames) continue;
      FakeFrontend f;
      const int agree = s == SensorHealth::kEvents ? events_agree : frames_agree;
      for (int i = 0; i < 40; ++i)
        f.add(k, Eigen::Vector2f(20.0f + 5.0f * static_cast<float>(i), 90.0f), i < agree ? 0.0 : 10.0);
      health.observeTracks(s, f, k, efio::SE3());
    }
    return health.disowned(true, with_frames, probation);
  };
  const SensorHealthParams p;  // lost_frames 8, lost_agreeing_fraction 0.2 (8 of 40; 16 of 40 had agreed)
  SensorHealth health;
  std::size_t k = 0;
  for (; k < 5; ++k) CHECK_FALSE(frame(health, k, 30, 30));
  for (std::size_t bad = 1; bad < p.lost_frames; ++bad, ++k) CHECK_FALSE(frame(health, k, 7, 5));
  CHECK(frame(health, k++, 7, 5));  // the 8th frame in a row with under 8 of 40 agreeing
  CHECK(frame(health, k++, 0, 0));
  CHECK_FALSE(frame(health, k++, 8, 0));  // 8 of the events agree again

  SensorHealth one_bad;  // the frames disagree, the events hold: the frames are weighted down, not lost
  for (std::size_t i = 0; i < 5; ++i) frame(one_bad, i, 30, 30);
  for (std::size_t i = 5; i < 20; ++i) CHECK_FALSE(frame(one_bad, i, 30, 0));

  SensorHealth never;  // never had landmarks that agreed (a start without parallax): no verdict
  for (std::size_t i = 0; i < 20; ++i) CHECK_FALSE(frame(never, i, 0, 0));

  SensorHealth late;  // the landmarks went away longer than lost_frames before the streak
  for (std::size_t i = 0; i < 5; ++i) frame(late, i, 30, 30);
  for (std::size_t i = 5; i < 5 + p.lost_frames + 1; ++i) frame(late, i, 12, 12);  // between the two fractions
  for (std::size_t i = 0; i < 20; ++i) CHECK_FALSE(frame(late, 20 + i, 0, 0));

  // On probation (restarted from a loss): a window whose new landmarks agreed no better
  // than between the two fractions is judged when they go.
  SensorHealth restarted;
  for (std::size_t i = 0; i < 5; ++i) frame(restarted, i, 30, 30, true, true);
  for (std::size_t i = 5; i < 5 + p.lost_frames + 1; ++i) CHECK_FALSE(frame(restarted, i, 12, 12, true, true));
  for (std::size_t bad = 1; bad < p.lost_frames; ++bad) CHECK_FALSE(frame(restarted, 20 + bad, 0, 0, true, true));
  CHECK(frame(restarted, 30, 0, 0, true, true));
  SensorHealth never_restarted;  // but not one that never had any
  for (std::size_t i = 0; i < 20; ++i) CHECK_FALSE(frame(never_restarted, i, 0, 0, true, true));

  // A configuration with one sensor is never judged so: it disagrees as much when it
  // degrades (events in the dark) as when the IMU is wrong.
  SensorHealth events_only;
  for (std::size_t i = 0; i < 5; ++i) frame(events_only, i, 30, 0, false);
  for (std::size_t i = 5; i < 20; ++i) CHECK_FALSE(frame(events_only, i, 2, 0, false));
}
