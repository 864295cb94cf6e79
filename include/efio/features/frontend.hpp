#pragma once
// The per-sensor frontend (paper section III-A, "Feature Tracking"): features are detected,
// tracked frame to frame with an IMU-predicted initial guess, filtered by 2-point RANSAC
// with the known rotation, and triangulated from their track once the parallax allows:
// a *candidate* then becomes *persistent*, with a 3D landmark. The same code runs on
// standard frames (sensor 1) and on motion-compensated event frames (sensor 0).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <map>
#include <set>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "efio/camera/camera.hpp"
#include "efio/core/se3.hpp"
#include "efio/features/detector.hpp"
#include "efio/features/rotation_warp.hpp"
#include "efio/features/tracker.hpp"
#include "efio/geometry/ransac.hpp"
#include "efio/geometry/triangulation.hpp"

namespace efio::features {

struct Observation {
  std::size_t frame;
  Eigen::Vector2f px;
};

struct Track {
  std::uint64_t id = 0;
  Eigen::Vector2f px = Eigen::Vector2f::Zero();  ///< in the latest frame
  std::vector<Observation> history;              ///< oldest first, bounded
  bool persistent = false;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero(); ///< the landmark, when persistent
  std::size_t anchor_frame = 0;                  ///< the frame its patch is tracked from
  Eigen::Vector2f anchor_px = Eigen::Vector2f::Zero();
};

struct FrontendParams {
  std::size_t min_tracked = 80;    ///< detect again below this many tracks
  /// Each feature is tracked from the image where it was detected (its anchor), warped by
  /// the rotation since then, so the patches the tracker compares differ only by the
  /// parallax of the translation: no frame-to-frame drift, and no bias from patches that
  /// rotate or change scale across the strong lens distortion.
  std::size_t max_anchor_age = 30;  ///< frames; then the feature is re-anchored
  std::size_t max_history = 40;    ///< observations kept per track
  double max_reprojection = 3.0;   ///< px; a persistent track further off its landmark is dropped
  geometry::TriangulationParams triangulation;
  geometry::RansacParams ransac;
};

/// What a frame's pose knows. Before an initialisation it is the gyroscope's rotation with
/// no translation: rays from it triangulate nothing real, only points that the next frame
/// finds off their landmark (and drops their tracks, which the initialisation needs).
enum class PoseKnowledge {
  Full,          ///< an estimate of the whole pose: tracks are triangulated once the parallax allows
  RotationOnly,  ///< the rotation alone: tracks are followed, none is triangulated
};

struct FrontendStats {
  std::size_t tracked = 0, lost = 0, rejected = 0, detected = 0, triangulated = 0, dropped = 0;
  std::size_t masked = 0;  ///< tracks that left the usable area
};

template <Detector D, Tracker T>
class Frontend {
 public:
  Frontend(const camera::Camera& camera, D detector = {}, T tracker = {}, FrontendParams params = {}, std::uint64_t id_base = 0)
      : camera_(camera), detector_(std::move(detector)), tracker_(std::move(tracker)), p_(params), next_id_(id_base),
        warp_(camera) {}

  /// Processes frame `frame` (8-bit image) taken at the camera pose T_W_C (the best
  /// estimate available: IMU prediction, later the backend's). `usable` (CV_8U, non-zero
  /// where a patch may be, as usableArea() makes it; empty: everywhere) bounds where
  /// features are detected and tracked.
  const FrontendStats& process(std::size_t frame, const cv::Mat& image, const SE3& T_W_C, const cv::Mat& usable = {},
                               PoseKnowledge pose = PoseKnowledge::Full) {
    stats_ = {};
    poses_[frame] = T_W_C;
    if (has_prev_ && !tracks_.empty()) trackFrom(frame, image, T_W_C, usable);
    if (pose == PoseKnowledge::Full) triangulateCandidates();
    images_[frame] = image.clone();
    if (tracks_.size() < p_.min_tracked) detect(frame, image, usable);
    has_prev_ = true;
    prev_frame_ = frame;
    // Keep the images some track is anchored to, and the poses of the tracks' history.
    std::set<std::size_t> anchors;
    for (const auto& t : tracks_) anchors.insert(t.anchor_frame);
    for (auto it = images_.begin(); it != images_.end();) it = anchors.count(it->first) ? std::next(it) : images_.erase(it);
    while (poses_.size() > std::max(p_.max_history, p_.max_anchor_age) + 2) poses_.erase(poses_.begin());
    return stats_;
  }

  /// A refined pose (from the backend) for a frame still in the tracks' history.
  void setPose(std::size_t frame, const SE3& T_W_C) {
    if (poses_.count(frame)) poses_[frame] = T_W_C;
  }

  /// Moves the tracks into another world frame (after an initialisation found where the
  /// frames were): the frames in `T_W_C` get those poses, every other frame's pose is
  /// forgotten (tracks anchored there end), and the tracks in `p_W` become persistent
  /// with those landmarks.
  void rebase(const std::map<std::size_t, SE3>& T_W_C, const std::map<std::uint64_t, Eigen::Vector3d>& p_W) {
    poses_ = T_W_C;
    for (Track& t : tracks_) {
      if (const auto it = p_W.find(t.id); it != p_W.end()) {
        t.persistent = true;
        t.p_W = it->second;
      } else {
        t.persistent = false;
      }
    }
  }

  /// Refined landmark positions (from the backend), by track id; unknown ids are ignored.
  void setLandmarks(const std::map<std::uint64_t, Eigen::Vector3d>& p_W) {
    for (Track& t : tracks_) {
      const auto it = p_W.find(t.id);
      if (t.persistent && it != p_W.end()) t.p_W = it->second;
    }
  }

  const std::vector<Track>& tracks() const { return tracks_; }
  const camera::Camera& camera() const { return camera_; }
  const FrontendStats& stats() const { return stats_; }

 private:
  static bool isUsable(const cv::Mat& usable, const Eigen::Vector2f& px) {
    if (usable.empty()) return true;
    const int x = static_cast<int>(std::lround(px.x())), y = static_cast<int>(std::lround(px.y()));
    return x >= 0 && y >= 0 && x < usable.cols && y < usable.rows && usable.at<std::uint8_t>(y, x) != 0;
  }

  void trackFrom(std::size_t frame, const cv::Mat& image, const SE3& T_W_C, const cv::Mat& usable) {
    const SE3 T_C_W = T_W_C.inverse();
    const SO3 R_curr_prev = T_C_W.so3() * poses_.at(prev_frame_).so3();
    const std::size_t n = tracks_.size();
    std::vector<Eigen::Vector2f> from(n), to(n);
    std::vector<bool> ok(n, false);
    // One tracking pass per anchor frame, all into the current image prepared once.
    if constexpr (PreparedTracker<T>) tracker_.prepare(image, current_);
    std::map<std::size_t, std::vector<std::size_t>> by_anchor;
    for (std::size_t i = 0; i < n; ++i) by_anchor[tracks_[i].anchor_frame].push_back(i);
    for (const auto& [anchor, members] : by_anchor) {
      const auto pose = poses_.find(anchor);
      const auto img = images_.find(anchor);
      if (pose == poses_.end() || img == images_.end()) continue;  // lost its anchor: dropped
      const SO3 R_curr_anchor = T_C_W.so3() * pose->second.so3();
      const cv::Mat& reference = warp_.apply(img->second, R_curr_anchor.inverse());
      std::vector<Eigen::Vector2f> f, g;
      std::vector<std::size_t> idx;
      for (std::size_t i : members) {
        const Track& t = tracks_[i];
        const auto in_warped = camera_.project(R_curr_anchor * camera_.backProject(t.anchor_px.cast<double>()));
        if (!in_warped || !camera_.isInside(*in_warped, 1.0)) continue;
        // The initial guess: the landmark's projection when known, else the last position
        // rotated into this frame.
        std::optional<Eigen::Vector2d> guess;
        if (t.persistent) guess = camera_.project(T_C_W * t.p_W);
        if (!guess) guess = camera_.project(R_curr_prev * camera_.backProject(t.px.cast<double>()));
        f.push_back(in_warped->cast<float>());
        g.push_back(guess && camera_.isInside(*guess) ? Eigen::Vector2f(guess->template cast<float>()) : f.back());
        idx.push_back(i);
      }
      std::vector<bool> good;
      if constexpr (PreparedTracker<T>) {
        tracker_.prepare(reference, anchor_);
        tracker_.track(anchor_, current_, f, g, good);
      } else {
        tracker_.track(reference, image, f, g, good);
      }
      for (std::size_t k = 0; k < idx.size(); ++k) {
        to[idx[k]] = g[k];
        ok[idx[k]] = good[k];
        if (good[k] && !isUsable(usable, g[k])) {
          ok[idx[k]] = false;
          ++stats_.masked;
        }
      }
    }
    for (std::size_t i = 0; i < n; ++i) from[i] = tracks_[i].px;  // RANSAC: previous and current positions
    // RANSAC on the tracked ones with the known rotation.
    std::vector<Eigen::Vector3d> f1, f2;
    std::vector<std::size_t> index;
    for (std::size_t i = 0; i < tracks_.size(); ++i) {
      if (!ok[i]) continue;
      f1.push_back(camera_.backProject(from[i].cast<double>()));
      f2.push_back(camera_.backProject(to[i].cast<double>()));
      index.push_back(i);
    }
    std::vector<bool> inlier;
    geometry::translationRansac(R_curr_prev, f1, f2, inlier, p_.ransac);
    for (std::size_t k = 0; k < index.size(); ++k)
      if (!inlier[k]) {
        ok[index[k]] = false;
        ++stats_.rejected;
      }
    std::vector<Track> kept;
    kept.reserve(tracks_.size());
    for (std::size_t i = 0; i < tracks_.size(); ++i) {
      if (!ok[i]) {
        ++stats_.lost;
        continue;
      }
      Track& t = tracks_[i];
      t.px = to[i];
      t.history.push_back({frame, to[i]});
      if (frame - t.anchor_frame >= p_.max_anchor_age) {
        t.anchor_frame = frame;
        t.anchor_px = to[i];
      }
      if (t.history.size() > p_.max_history) t.history.erase(t.history.begin());
      if (t.persistent) {  // keep persistent tracks consistent with their landmark
        const auto px = camera_.project(T_C_W * t.p_W);
        if (!px || (*px - to[i].cast<double>()).norm() > p_.max_reprojection) {
          ++stats_.dropped;
          continue;
        }
      }
      kept.push_back(std::move(t));
    }
    tracks_ = std::move(kept);
    stats_.tracked = tracks_.size();
  }

  // An earlier image as the current camera would see it after the rotation alone
  // (R_prev_curr: current to earlier camera): each pixel's bearing rotated into the earlier
  // camera and projected there.
  void triangulateCandidates() {
    std::vector<geometry::RayObservation> rays;
    for (Track& t : tracks_) {
      if (t.persistent || t.history.size() < 3) continue;
      rays.clear();
      for (const auto& o : t.history) {
        const auto pose = poses_.find(o.frame);
        if (pose != poses_.end()) rays.push_back({pose->second, camera_.backProject(o.px.cast<double>())});
      }
      const auto tri = geometry::triangulate(rays, p_.triangulation);
      if (!tri.ok()) continue;
      t.persistent = true;
      t.p_W = tri.p_W;
      ++stats_.triangulated;
    }
  }

  void detect(std::size_t frame, const cv::Mat& image, const cv::Mat& usable) {
    std::vector<Eigen::Vector2f> tracked, fresh;
    for (const auto& t : tracks_) tracked.push_back(t.px);
    if constexpr (MaskedDetector<D>) {
      detector_.detect(image, usable, tracked, fresh);
    } else {  // a detector without masks: its corners outside the usable area are dropped
      detector_.detect(image, tracked, fresh);
      std::erase_if(fresh, [&](const Eigen::Vector2f& px) { return !isUsable(usable, px); });
    }
    for (const auto& px : fresh) {
      Track t;
      t.id = next_id_++;
      t.px = px;
      t.anchor_frame = frame;
      t.anchor_px = px;
      t.history.push_back({frame, px});
      tracks_.push_back(std::move(t));
    }
    stats_.detected = fresh.size();
  }

  camera::Camera camera_;
  D detector_;
  T tracker_;
  FrontendParams p_;
  std::uint64_t next_id_;
  std::vector<Track> tracks_;
  std::map<std::size_t, SE3> poses_;
  std::map<std::size_t, cv::Mat> images_;  // the anchor images
  bool has_prev_ = false;
  std::size_t prev_frame_ = 0;
  RotationWarp warp_;  // the anchor images, rotated to the current frame
  PreparedImage<T> current_, anchor_;  // kept between frames: their buffers are reused
  FrontendStats stats_;
};

/// Keyframe selection (as the original): a new keyframe when the share of the last
/// keyframe's features still tracked falls below a fraction, or when their median parallax
/// exceeds a threshold. A slow motion (out of a hover, say) may not reach that parallax
/// for seconds, or ever when it goes to and fro: the window's older poses are then all
/// from before it, and its scale drifts (hover-move, 2 scenes x 3 seeds: 3.6 cm after the
/// move). So a keyframe also comes after `slow_frames` frames without one, once the
/// parallax exceeds `slow_parallax`; in a normal motion the first rule fires long before.
/// Lowering min_median_parallax to 8 px instead helped the slow motions as much but made
/// the moving starts and several F+I runs worse (docs/results.md).
struct KeyframeSelector {
  struct Params {
    double min_tracked_fraction = 0.6;
    double min_median_parallax = 15.0;  ///< px
    std::size_t slow_frames = 24;
    double slow_parallax = 5.0;  ///< px
    /// When the tracks that agree with the prediction (both sensors) fall below this
    /// fraction of the frame before's, that frame is kept as a keyframe: it is the last
    /// to have seen the scene (lights going out, an event burst), and as a non-keyframe
    /// its observations would leave the window with it, the velocity then resting on the
    /// IMU from an older keyframe.
    double keep_before_loss = 1.0 / 3.0;
    std::size_t keep_min_agreeing = 20;  ///< tracks the frame before needs for that
  };
  /// Whether the frame before the current one is to be kept as a keyframe (above).
  bool keepPrevious(std::size_t agreeing_before, std::size_t agreeing_now) const {
    return agreeing_before >= params.keep_min_agreeing &&
           static_cast<double>(agreeing_now) < params.keep_before_loss * static_cast<double>(agreeing_before);
  }
  Params params;

  bool isKeyframe(std::size_t tracked_since_keyframe, std::size_t at_keyframe, double median_parallax_px,
                  std::size_t frames_since_keyframe = 0) const {
    if (at_keyframe == 0) return true;
    return static_cast<double>(tracked_since_keyframe) < params.min_tracked_fraction * static_cast<double>(at_keyframe) ||
           median_parallax_px > params.min_median_parallax ||
           (frames_since_keyframe >= params.slow_frames && median_parallax_px > params.slow_parallax);
  }
};

}  // namespace efio::features
