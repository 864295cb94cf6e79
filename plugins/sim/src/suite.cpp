#include "efio/plugins/sim/suite.hpp"

#include <cstdio>
#include <tuple>

namespace efio::sim {

namespace {

SuiteCase make(std::string name, std::string condition, const std::string& scene, MotionKind motion, unsigned seed,
               double duration) {
  SuiteCase c;
  c.name = std::move(name);
  c.condition = std::move(condition);
  c.params.scene = scene;
  c.params.trajectory.kind = motion;
  c.params.trajectory.duration = duration;
  c.params.seed = seed;
  return c;
}

std::string gainName(double g) {
  char s[16];
  std::snprintf(s, sizeof s, "g%.2g", g);
  return s;
}

}  // namespace

std::vector<SuiteCase> hardSuite(double duration) {
  std::vector<SuiteCase> out;
  const double T = duration;
  // Plain sequences: the reference the hard ones are compared with.
  out.push_back(make("plain-poster", "plain", "poster", MotionKind::SixDof, 11, T));
  out.push_back(make("plain-boxes", "plain", "boxes", MotionKind::SixDof, 12, T));
  out.push_back(make("plain-shapes", "plain", "shapes", MotionKind::SixDof, 13, T));  // few corners for the frames

  // HDR: a large over-exposed region with a dark remainder, fixed on the sensor or in the
  // scene, at several frame gains; and the scenes' spotlights.
  unsigned seed = 20;
  for (const auto& [scene, region, gain] : {std::tuple{"poster", BrightRegion::Image, 0.15}, std::tuple{"boxes", BrightRegion::Image, 0.3},
                                            std::tuple{"poster", BrightRegion::World, 0.15}, std::tuple{"boxes", BrightRegion::World, 0.5}}) {
    SuiteCase c = make(std::string("hdr-") + (region == BrightRegion::Image ? "image-" : "world-") + scene + "-" + gainName(gain), "hdr",
                       scene, MotionKind::SixDof, seed++, T);
    c.params.illumination.bright = region;
    c.params.frames.gain = gain;
    out.push_back(c);
  }
  {
    SuiteCase c = make("hdr-spotlights-boxes", "hdr", "boxes", MotionKind::SixDof, seed++, T);
    c.params.illumination.hdr = true;
    out.push_back(c);
  }

  // Lights off for a third of the sequence, on every scene: nearly black, noisy frames.
  seed = 30;
  const auto lightsOff = [&](const char* scene, double bandwidth_hz) {
    SuiteCase c = make(std::string(bandwidth_hz > 0 ? "lights-off-slow-" : "lights-off-") + scene, "lights-off", scene,
                       MotionKind::SixDof, seed++, T);
    c.params.illumination.lights_off_start = 0.45 * T;
    c.params.illumination.lights_off_duration = 0.3 * T;
    c.params.events.bandwidth_hz = bandwidth_hz;
    out.push_back(c);
  };
  for (const char* scene : {"poster", "boxes", "shapes"}) lightsOff(scene, 0);
  // The same with the pixels of a real sensor, whose photoreceptor slows down in the dark
  // (300 Hz at radiance 1: 60 ms at the dark poster's): late, smeared events there.
  for (const char* scene : {"poster", "shapes"}) lightsOff(scene, 300);

  // Hovers: still, ending in slow motion, drifting slowly.
  {
    SuiteCase c = make("hover-boxes", "hover", "boxes", MotionKind::Hover, 40, T);
    c.metric = SuiteMetric::StillHover;
    out.push_back(c);
  }
  seed = 41;
  for (const char* scene : {"poster", "boxes"}) {
    SuiteCase c = make(std::string("hover-move-") + scene, "hover", scene, MotionKind::HoverThenMove, seed++, T);
    c.params.trajectory.hover_translation = 0.001;
    c.params.trajectory.hover_rotation = 0.002;
    c.params.trajectory.move_start = 0.6 * T;
    c.metric = SuiteMetric::AfterMove;
    c.move_start = c.params.trajectory.move_start;
    out.push_back(c);
  }
  {
    SuiteCase c = make("drift-poster", "hover", "poster", MotionKind::SlowDrift, seed++, T);
    c.params.trajectory.drift_speed = 0.01;
    c.metric = SuiteMetric::AfterMove;
    c.relative_only = true;
    c.move_start = c.params.trajectory.static_duration;
    out.push_back(c);
  }

  // Fast motion with long exposures (blurred frames).
  {
    SuiteCase c = make("fast-poster-18ms", "fast", "poster", MotionKind::SixDof, 50, T);
    c.params.trajectory.frequency_scale = 1.6;
    c.params.frames.exposure = milliseconds(18);
    out.push_back(c);
  }

  // Weak events: low contrast thresholds and ten times the background activity.
  {
    SuiteCase c = make("weak-events-boxes", "weak-events", "boxes", MotionKind::SixDof, 60, T);
    c.params.events.contrast = 0.15;
    c.params.events.contrast_sigma = 0.04;
    c.params.events.noise_rate = 1.0;
    out.push_back(c);
  }

  // Starts in motion: the first 40 % dropped, at full hand-held speed.
  seed = 70;
  for (const char* scene : {"poster", "boxes", "shapes"}) {
    SuiteCase c = make(std::string("moving-start-") + scene, "moving-start", scene, MotionKind::SixDof, seed++, T);
    c.start = 0.4 * T;
    out.push_back(c);
  }
  return out;
}

SuiteCase suiteCase(const std::string& name, double duration) {
  std::string names;
  for (auto& c : hardSuite(duration)) {
    if (c.name == name) return c;
    names += (names.empty() ? "" : ", ") + c.name;
  }
  throw ConfigError("unknown suite case '" + name + "' (" + names + ")");
}

}  // namespace efio::sim
