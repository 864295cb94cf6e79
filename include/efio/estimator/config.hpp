#pragma once
// An estimator is composed at compile time from policies named by a Config: the event
// window, the depth source of motion compensation, the feature detector and tracker, the
// backend and the initialisation, plus which cameras it uses. Three configurations ship (and are compiled
// once, in the efio::estimator library); docs/writing-a-policy.md shows how to write more.
#include <concepts>

#include "efio/backend/backend.hpp"
#include "efio/events/depth.hpp"
#include "efio/estimator/initializer.hpp"
#include "efio/events/window.hpp"
#include "efio/features/detector.hpp"
#include "efio/features/tracker.hpp"

namespace efio::backend {
class CeresSlidingWindow;
}

namespace efio::estimator {

template <class C>
concept Config = requires {
  { C::name } -> std::convertible_to<const char*>;
  { C::use_events } -> std::convertible_to<bool>;
  { C::use_frames } -> std::convertible_to<bool>;
  typename C::Window;
  typename C::Depth;
  typename C::Detector;
  typename C::Tracker;
  typename C::Backend;
  typename C::Initializer;
} && events::EventWindow<typename C::Window> && events::DepthSource<typename C::Depth> &&
    features::Detector<typename C::Detector> && features::Tracker<typename C::Tracker> &&
    Initializer<typename C::Initializer> && (C::use_events || C::use_frames);

/// The paper's policies: N events per window, median landmark depth, FAST on a grid, KLT,
/// the Ceres sliding window; initialisation still or in motion, whichever comes first.
struct PaperPolicies {
  using Window = events::FixedCountWindow;
  using Depth = events::MedianLandmarkDepth;
  using Detector = features::FastGridDetector;
  using Tracker = features::PyramidalKlt;
  using Backend = backend::CeresSlidingWindow;
  using Initializer = StaticOrDynamicInit;
};

/// Events, frames and IMU: the paper's fusion ("Ultimate SLAM").
struct EventsFramesImu : PaperPolicies {
  static constexpr const char* name = "efi";
  static constexpr bool use_events = true, use_frames = true;
};
/// Events and IMU (the paper's E+I).
struct EventsImu : PaperPolicies {
  static constexpr const char* name = "ei";
  static constexpr bool use_events = true, use_frames = false;
};
/// Frames and IMU (the paper's F+I, a standard visual-inertial odometry).
struct FramesImu : PaperPolicies {
  static constexpr const char* name = "fi";
  static constexpr bool use_events = false, use_frames = true;
};

}  // namespace efio::estimator
