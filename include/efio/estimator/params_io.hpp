#pragma once
// Every estimator parameter by name ("backend.frames", "window.count", ...): printed with
// its default by `efio_run --print-params`, overridden from a YAML file by `--params`.
// The YAML may be flat (`backend.frames: 5`) or nested (`backend: {frames: 5}`); an
// unknown name is an error naming it, never silently ignored.
#include <algorithm>
#include <functional>
#include <ostream>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "efio/core/error.hpp"
#include "efio/estimator/estimator.hpp"

namespace efio::estimator {

/// A reference to one parameter of a known type.
using ParamRef = std::variant<double*, float*, int*, std::size_t*, bool*, Duration*>;

struct NamedParam {
  std::string name;
  ParamRef ref;
  std::string help;
};

/// The parameters of the paper's policies and the estimator (for configurations using
/// PaperPolicies; a custom policy adds its own to this list).
template <Config C>
std::vector<NamedParam> parameterTable(Params<C>& p) {
  std::vector<NamedParam> t;
  auto add = [&](std::string name, ParamRef ref, std::string help) { t.push_back({std::move(name), ref, std::move(help)}); };
  if constexpr (std::is_same_v<typename C::Window, events::FixedCountWindow>)
    add("window.count", &p.window.count, "N, events per event frame");
  if constexpr (std::is_same_v<typename C::Depth, events::MedianLandmarkDepth>) {
    add("depth.fallback_depth", &p.depth.fallback_depth, "m, scene depth before any landmark is known");
    add("depth.min_landmarks", &p.depth.min_landmarks, "landmarks needed for a median depth");
  }
  if constexpr (std::is_same_v<typename C::Detector, features::FastGridDetector>) {
    add("detector.threshold", &p.detector.threshold, "FAST threshold (8 bit)");
  add("detector.contrast_reference", &p.detector.contrast_reference, "DN of image std at and above which the FAST threshold is as given (lower: scaled down; 0: off)");
  add("detector.min_threshold", &p.detector.min_threshold, "lowest FAST threshold in dim frames");
    add("detector.bucket", &p.detector.bucket, "px, bucket side");
    add("detector.per_bucket", &p.detector.per_bucket, "new features per bucket");
    add("detector.border", &p.detector.border, "px kept free at the border");
    add("detector.max_features", &p.detector.max_features, "features per image");
  }
  if constexpr (std::is_same_v<typename C::Tracker, features::PyramidalKlt>) {
    add("tracker.levels", &p.tracker.levels, "pyramid levels");
    add("tracker.patch", &p.tracker.patch, "px, KLT window side");
    add("tracker.iterations", &p.tracker.iterations, "KLT iterations");
    add("tracker.max_forward_backward", &p.tracker.max_forward_backward, "px, forward-backward check");
  }
  if constexpr (std::is_same_v<typename C::Backend, backend::CeresSlidingWindow>) {
    add("backend.frames", &p.backend.frames, "K, recent frames with velocity and biases");
    add("backend.keyframes", &p.backend.keyframes, "M, older keyframes (pose only)");
    add("backend.sigma_px_events", &p.backend.sigma_px[0], "px, reprojection sigma of event-frame features");
    add("backend.sigma_px_frames", &p.backend.sigma_px[1], "px, reprojection sigma of frame features");
    add("backend.huber", &p.backend.huber, "robust loss threshold, sigma");
    add("backend.reject", &p.backend.reject, "sigma; observations further off are dropped");
    add("backend.zero_velocity_sigma", &p.backend.zero_velocity_sigma, "m/s, no-motion prior");
    add("backend.hold_sigma", &p.backend.hold_sigma, "m, how far a hovering body strays from its hold position (Cauchy scale)");
    add("backend.initial_gyro_bias_sigma", &p.backend.initial_gyro_bias_sigma, "rad/s, prior on the gyro bias at the first state");
    add("backend.initial_acc_bias_sigma", &p.backend.initial_acc_bias_sigma, "m/s^2, prior on the accelerometer bias at the first state");
    add("backend.min_observations", &p.backend.min_observations, "observations before a landmark is optimised");
    add("backend.max_iterations", &p.backend.max_iterations, "Ceres iterations per frame");
    add("backend.initial_trust_region", &p.backend.initial_trust_region, "Ceres' first trust region radius (damping 1/radius)");
    add("backend.estimate_latency_events", &p.backend.estimate_latency[0], "estimate the event tracks' latency along their image velocity");
    add("backend.estimate_latency_frames", &p.backend.estimate_latency[1], "estimate the frame tracks' latency along their image velocity");
    add("backend.latency_gain", &p.backend.latency_gain, "fraction of the residuals' latency taken per optimisation");
    add("backend.min_latency", &p.backend.min_latency, "s, lower bound of an estimated latency");
    add("backend.max_latency", &p.backend.max_latency, "s, upper bound of an estimated latency");
    add("backend.marginalize_landmarks_of_every_frame", &p.backend.marginalize_landmarks_of_every_frame,
        "keep every frame's visual information in the prior (else only keyframes')");
  }
  add("event_frame.bucket", &p.event_frame.bucket, "s, time span of one linearised warp");
  add("event_frame.white", &p.event_frame_white, "events per white pixel of the tracked image");
  add("event_frame.min_events", &p.min_window_events, "fewer events in the window: no event frame");
  add("event_frame.step_polarity_share", &p.brightness_step.min_polarity_share,
      "a brightness step: one polarity has this share of the window's events");
  add("event_frame.step_rate_ratio", &p.brightness_step.min_rate_ratio, "and their rate is this many times the last window's");
  add("window.dark_max_flow", &p.dark_max_flow, "px; after the light went down and until it comes up, no event in a window from before the image moved this much (0: no bound)");
  add("frontend.min_tracked", &p.frontend.min_tracked, "detect again below this many tracks");
  add("frontend.max_anchor_age", &p.frontend.max_anchor_age, "frames before a feature is re-anchored");
  add("frontend.max_reprojection", &p.frontend.max_reprojection, "px, persistent track vs its landmark");
  add("frontend.ransac_threshold", &p.frontend.ransac.threshold, "rad, 2-point RANSAC threshold");
  add("frontend.triangulation_min_conditioning", &p.frontend.triangulation.min_conditioning, "parallax needed");
  add("frontend.triangulation_max_angular_error", &p.frontend.triangulation.max_angular_error, "rad per ray");
  add("keyframes.min_tracked_fraction", &p.keyframes.min_tracked_fraction, "keyframe when fewer tracks survive");
  add("keyframes.min_median_parallax", &p.keyframes.min_median_parallax, "px, keyframe beyond this parallax");
  add("keyframes.slow_frames", &p.keyframes.slow_frames, "frames without a keyframe after which keyframes.slow_parallax suffices");
  add("keyframes.slow_parallax", &p.keyframes.slow_parallax, "px, keyframe beyond this parallax after keyframes.slow_frames frames");
  add("keyframes.keep_before_loss", &p.keyframes.keep_before_loss,
      "the frame before is kept as a keyframe when the agreeing tracks fall below this fraction of its");
  add("keyframes.keep_min_agreeing", &p.keyframes.keep_min_agreeing, "agreeing tracks the frame before needs for that");
  add("init.window", &p.init.still.window, "s of still data for static initialisation");
  add("init.restart_window", &p.init.still_restart_window, "s of still data for a static re-initialisation");
  add("init.event_span", &p.init.event_span, "s; before the first state, event frames are rendered from this last part of the window (0: all)");
  add("init.dynamic.min_duration", &p.init.dynamic.min_duration, "s of tracks before the first in-motion attempt");
  add("init.dynamic.max_duration", &p.init.dynamic.max_duration, "s of tracks kept for the in-motion initialisation");
  add("init.dynamic.min_points_events", &p.init.dynamic.min_points[0], "event-frame points with parallax needed to initialise in motion");
  add("init.dynamic.min_points_frames", &p.init.dynamic.min_points[1], "frame points with parallax needed (with both cameras, the shares add up)");
  add("init.dynamic.min_parallax", &p.init.dynamic.min_parallax, "rad between a point's first and last bearing, rotation removed");
  add("init.dynamic.min_excitation", &p.init.dynamic.min_excitation, "m/s^2, RMS of the specific force about its mean (rotation removed)");
  add("init.dynamic.max_gravity_error", &p.init.dynamic.max_gravity_error, "relative error of the solved |g| accepted");
  add("init.dynamic.max_velocity_sigma", &p.init.dynamic.max_velocity_sigma, "m/s, the velocity's uncertainty accepted");
  add("init.dynamic.min_noise_scale", &p.init.dynamic.min_noise_scale, "the velocity's uncertainty uses the measured bearing noise, at least this fraction of bearing_sigma");
  add("init.dynamic.bearing_sigma_events", &p.init.dynamic.bearing_sigma[0], "rad, an event-frame bearing's noise before initialisation");
  add("init.dynamic.bearing_sigma_frames", &p.init.dynamic.bearing_sigma[1], "rad, a frame bearing's noise");
  add("init.dynamic.max_rms_sigmas", &p.init.dynamic.max_rms_sigmas, "RMS bearing error of the solution accepted, in bearing sigmas");
  add("init.dynamic.gyro_bias_sigma", &p.init.dynamic.gyro_bias_sigma, "rad/s, the window's gyro bias prior after an in-motion start (the bias is not measured there)");
  add("still.window", &p.still_events.window, "s, event-rate window of the no-motion detector");
  add("still.min_rate", &p.still_events.min_rate, "events/s; below it the sensor is still");
  add("hold.px", &p.hold_px, "px; a hover when the median track motion (rotation removed) over hold.frames frames is below; it ends when they moved this much since");
  add("health.saturated_dn", &p.health.usable.saturated_dn, "8 bit; frame pixels at or above are clipped (unusable)");
  add("health.dark_dn", &p.health.usable.dark_dn, "8 bit; frame pixels at or below are noise (unusable) unless near a lit area (health.edge_dn)");
  add("health.edge_dn", &p.health.usable.edge_dn, "8 bit; lit: at least this over 3x3 pixels, not clipped; a near-black pixel within 2 health.margin of a lit one is an edge's dark side");
  add("health.margin", &p.health.usable.margin, "px; no feature patch reaches an unusable pixel this close");
  add("health.min_usable_fraction", &p.health.min_usable_fraction, "a frame with less usable area is not tracked");
  add("health.agree_px", &p.health.agree_px, "px; a track this close to its landmark at the IMU prediction agrees");
  add("health.main_min_score", &p.health.main_min_score, "agreeing frame tracks below which the events may become the main sensor");
  add("health.switch_ratio", &p.health.switch_ratio, "the events become main when they score this many times more than the frames");
  add("health.reference_px", &p.health.reference_px, "px; a sensor's sigma scales by its median disagreement over this");
  add("health.max_sigma_scale", &p.health.max_sigma_scale, "largest scale of a sensor's reprojection sigma");
  add("health.lost_imu_chi2", &p.health.lost_imu_chi2, "lost when the median newest IMU factor chi2 over health.lost_frames exceeds");
  add("health.lost_frames", &p.health.lost_frames, "frames of the lost test");
  add("health.min_visual", &p.health.min_visual, "fewer visual residuals kept: a blind frame");
  add("health.max_blind_frames", &p.health.max_blind_frames, "blind frames in a row beyond which the estimate is IMU-only");
  add("health.max_adrift_frames", &p.health.max_adrift_frames,
      "blind frames in a row, each with a sensor tracking new_view_min_tracks, after which the estimate starts over");
  add("hold.max_landmarks", &p.hold_max_landmarks, "a hold begins only in a window with fewer landmarks");
  add("hold.min_tracks", &p.hold_min_tracks, "tracks the hover test needs (fewer: no hold)");
  add("hold.frames", &p.hold_frames, "frames over which the hover test measures motion");
  add("hold.release_frames", &p.hold_release_frames, "frames (at most) over which a hold's motion is measured to end it (below the track history, 40)");
  add("health.new_view_min_tracks", &p.health.new_view_min_tracks, "tracks a sensor needs at the frame before to judge a new view");
  add("health.new_view_survival", &p.health.new_view_survival, "a new view when fewer tracks than this fraction went on, on every sensor");
  add("health.new_view_lag", &p.health.new_view_lag, "an event window that grew by more than this fraction of the frame interval judges no new view");
  add("relost_window", &p.relost_window, "s; lost again this soon after a recovery: the Initializer starts a new gauge");
  add("max_speed", &p.max_speed, "m/s; a faster estimate is reset");
  add("max_imu_gap", &p.max_imu_gap, "s; a longer IMU gap stops the estimate, which restarts after it");
  add("backend_thread", &p.backend_thread, "run the backend on its own thread");
  add("parallel_frontends", &p.parallel_frontends, "E+F+I: the frames' frontend on its own thread (the same output)");
  return t;
}

inline std::string formatParam(const ParamRef& r) {
  return std::visit(
      [](auto* v) -> std::string {
        using T = std::remove_pointer_t<decltype(v)>;
        if constexpr (std::is_same_v<T, bool>) return *v ? "true" : "false";
        else if constexpr (std::is_same_v<T, Duration>) return std::to_string(nsToSeconds(*v));
        else return std::to_string(*v);
      },
      r);
}

template <Config C>
void printParams(std::ostream& out, Params<C>& p) {
  for (const auto& n : parameterTable(p)) out << n.name << ": " << formatParam(n.ref) << "  # " << n.help << '\n';
}

/// Applies a YAML file of overrides. Throws FileError naming the file and the parameter.
template <Config C>
void applyParams(const std::string& path, Params<C>& p) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw FileError(path, "cannot open file");
  } catch (const YAML::Exception& e) {
    throw FileError(path, static_cast<std::size_t>(e.mark.line + 1), "invalid YAML: " + e.msg);
  }
  if (root.IsNull()) return;
  if (!root.IsMap()) throw FileError(path, "expected a map of parameter names to values");
  auto table = parameterTable(p);
  std::function<void(const YAML::Node&, const std::string&)> walk = [&](const YAML::Node& node, const std::string& prefix) {
    for (const auto& kv : node) {
      const std::string name = prefix + kv.first.as<std::string>();
      if (kv.second.IsMap()) {
        walk(kv.second, name + ".");
        continue;
      }
      const auto it = std::find_if(table.begin(), table.end(), [&](const NamedParam& n) { return n.name == name; });
      const std::size_t line = static_cast<std::size_t>(kv.first.Mark().line + 1);
      if (it == table.end()) throw FileError(path, line, "unknown parameter '" + name + "' (efio_run --print-params lists them)");
      try {
        std::visit(
            [&](auto* v) {
              using T = std::remove_pointer_t<decltype(v)>;
              if constexpr (std::is_same_v<T, Duration>) *v = secondsToNs(kv.second.as<double>());
              else *v = kv.second.as<T>();
            },
            it->ref);
      } catch (const YAML::Exception&) {
        throw FileError(path, line, "parameter '" + name + "': cannot read '" + kv.second.as<std::string>("?") + "'");
      }
    }
  };
  walk(root, "");
}

}  // namespace efio::estimator
