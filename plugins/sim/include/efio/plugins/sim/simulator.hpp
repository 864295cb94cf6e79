#pragma once
// An event-camera simulator in the spirit of ESIM (Rebecq et al., CoRL 2018): ray-cast
// scenes, an analytic trajectory, events from per-pixel log-intensity threshold crossings,
// motion-blurred frames with limited dynamic range, and an IMU with the rig's noise model.
// It is a Source, generated batch by batch in bounded memory, deterministic for a seed.
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "efio/camera/bearing_table.hpp"
#include "efio/camera/rig.hpp"
#include "efio/core/auto_exposure.hpp"
#include "efio/core/source.hpp"
#include "efio/plugins/sim/scene.hpp"
#include "efio/plugins/sim/trajectory.hpp"

namespace efio::sim {

struct EventSimParams {
  bool enabled = true;
  double contrast = 0.25;        ///< mean contrast threshold C (log intensity)
  double contrast_sigma = 0.03;  ///< per-pixel spread of C
  Duration refractory = microseconds(50);
  double noise_rate = 0.1;       ///< background-activity events per pixel per second
  double log_eps = 1e-3;         ///< L = log(radiance + eps)
  /// Photoreceptor bandwidth (Hz) at radiance 1, proportional to the radiance (v2e's
  /// model): each pixel sees its log intensity through a first-order low-pass of that
  /// cut-off, so in the dark its events come late and smeared. 0: ideal pixels.
  double bandwidth_hz = 0.0;
  /// Hot pixels (a real sensor's defects): this many pixels, drawn by the seed, each
  /// firing on its own, at any light, at a rate log-uniform in [hot_rate_min, hot_rate_max]
  /// Hz and of one polarity, with a jittered period. 0: none. They take their own random
  /// stream, so the rest of a sequence stays the same.
  int hot_pixels = 0;
  double hot_rate_min = 100.0;
  double hot_rate_max = 5000.0;
  /// Adaptive render step: no pixel may change by more than max_log_change between two
  /// renders, except a fraction `edge_fraction` of pixels (occlusion edges, which change
  /// discontinuously whatever the step).
  double max_log_change = 0.125;
  double edge_fraction = 0.02;
  Duration min_step = microseconds(50);
  Duration max_step = milliseconds(5);
};

struct FrameSimParams {
  bool enabled = true;
  double rate = 24.0;                    ///< Hz
  Duration exposure = milliseconds(5);   ///< motion blur: radiance averaged over it
  int exposure_samples = 6;              ///< renders per exposure
  double gain = 0.9;                     ///< DN = 255 · gain · radiance at `exposure`, clipped to 8 bit
  double read_noise = 2.0;               ///< DN, Gaussian
  /// Auto exposure (off by default): after each frame the exposure follows the DAVIS
  /// source's controller (efio/core/auto_exposure.hpp), at most one frame period; DN scale
  /// with the exposure. A bright region entering the view then darkens the rest of the
  /// next frames, and a dark scene gets long, blurred exposures.
  AutoExposureParams auto_exposure = {.enabled = false};
};

struct ImuSimParams {
  bool enabled = true;
  double rate = 1000.0;                  ///< Hz
  Duration time_offset_cam_imu = 0;      ///< samples are stamped t_cam + offset
  double initial_gyro_bias_sigma = 0.005;  ///< rad/s, constant initial bias drawn per seed
  double initial_acc_bias_sigma = 0.05;    ///< m/s²
  bool noise = true;                     ///< white noise and bias random walk from the rig
};

/// Where an HDR scene's over-exposed region is.
enum class BrightRegion {
  None,
  Image,  ///< fixed on the sensor: the right part of every image (glare, a window filling it)
  World,  ///< fixed in the scene: what the start view shows in its right part (sunlit)
};

inline BrightRegion brightRegionFromString(const std::string& s) {
  if (s == "none") return BrightRegion::None;
  if (s == "image") return BrightRegion::Image;
  if (s == "world") return BrightRegion::World;
  throw ConfigError("unknown bright region '" + s + "' (none, image or world)");
}

struct IlluminationParams {
  bool hdr = false;                  ///< the scene's spotlights light parts 100× brighter
  /// HDR as a large region: radiance × bright_gain over the right `bright_fraction` of
  /// the view (the rest keeps its light: with a low frame gain, dark).
  BrightRegion bright = BrightRegion::None;
  double bright_fraction = 1.0 / 3.0;
  double bright_gain = 100.0;
  double lights_off_start = -1.0;    ///< s; negative: lights stay on
  double lights_off_duration = 0.0;  ///< s
  double dim_factor = 1.0 / 50.0;    ///< illumination while off
  double switch_duration = 0.02;     ///< s, the change is a ramp in log illumination
};

/// The DAVIS240C of the ECD (DAVIS-IJRR17 intrinsics, distortion and T_B_C) with a
/// realistic MEMS IMU (white noise as the ECD estimator assumes, small bias random walk).
camera::Rig defaultSimRig();

struct SimParams {
  std::string scene = "poster";  ///< a built-in scene name or a YAML file
  TrajectoryParams trajectory;
  EventSimParams events;
  FrameSimParams frames;
  ImuSimParams imu;
  IlluminationParams illumination;
  camera::Rig rig = defaultSimRig();
  unsigned seed = 1;
  Duration batch_duration = milliseconds(50);
  Duration ground_truth_period = milliseconds(5);  ///< 200 Hz, like the ECD motion capture
};

/// Renders linear radiance images of a scene through a camera.
class Renderer {
 public:
  Renderer(const Scene& scene, const camera::Camera& camera);
  /// Radiance per pixel (row-major floats) seen by a camera at T_W_C; `illumination`
  /// scales everything, `hdr` applies the spotlights.
  void render(const SE3& T_W_C, double illumination, bool hdr, float* radiance, float* depth = nullptr) const;
  const camera::Camera& camera() const { return camera_; }
  /// Radiance × gain for image columns x ≥ x0 (a smooth step `ramp_px` wide), always.
  void setBrightColumns(double x0, double gain, double ramp_px);
  /// Radiance × gain for scene points p with (p − point)·normal ≥ 0 (a smooth step
  /// `ramp_m` wide), always.
  void setBrightHalfSpace(const Eigen::Vector3d& point, const Eigen::Vector3d& normal, double gain, double ramp_m);

 private:
  const Scene& scene_;
  camera::Camera camera_;
  std::vector<float> rx_, ry_, rz_;  // unit ray per pixel in the camera frame
  double pixel_angle_;
  std::vector<float> column_gain_;  // per image column, empty: none
  struct HalfSpace {
    Eigen::Vector3d point, normal;
    double gain, ramp;
  };
  std::optional<HalfSpace> half_space_;
  // per-render scratch: the nearest hit per pixel
  mutable std::vector<float> t_, u_, v_, cos_, dx_, dy_, dz_;
  mutable std::vector<int> object_;
};

class SimSource final : public Source {
 public:
  explicit SimSource(SimParams params);
  ~SimSource() override;

  const SourceInfo& info() const override { return info_; }
  std::optional<Batch> next() override;

  const SimParams& params() const { return params_; }
  const Scene& scene() const { return *scene_; }
  const Renderer& renderer() const { return *renderer_; }
  const Trajectory& trajectory() const { return *trajectory_; }
  /// True camera pose T_W_C at time t (on the camera clock).
  SE3 cameraPose(Timestamp t) const;
  /// Global illumination factor at time t (1 with the lights on).
  double illumination(Timestamp t) const;
  /// Per-pixel contrast thresholds (positive and negative), for tests.
  const std::vector<float>& thresholdsOn() const { return c_on_; }
  const std::vector<float>& thresholdsOff() const { return c_off_; }
  /// The IMU biases of the next sample (they random-walk when the noise is on).
  const Eigen::Vector3d& gyroBias() const { return gyro_bias_; }
  const Eigen::Vector3d& accBias() const { return acc_bias_; }
  /// Renders taken so far (for the speed report).
  std::size_t renderCount() const { return renders_; }
  Duration duration() const { return end_; }

 private:
  void renderLog(Timestamp t, std::vector<float>& out);
  void lowPass(const std::vector<float>& before, std::vector<float>& after, Duration dt) const;
  void eventsUntil(Timestamp t_end, EventArray& out);
  Frame frameAt(Timestamp t_center);
  ImuSample imuSample(Timestamp stamp);

  SimParams params_;
  SourceInfo info_;
  std::unique_ptr<Scene> scene_;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<Trajectory> trajectory_;
  std::mt19937_64 rng_;
  Duration end_;
  Timestamp batch_start_ = 0;

  // event state
  std::vector<float> log_prev_, log_next_, ref_, c_on_, c_off_, scratch_;
  std::vector<Timestamp> last_event_;
  struct HotPixel {
    std::uint16_t x, y;
    bool polarity;
    double period_ns;
    Timestamp next;
  };
  std::vector<HotPixel> hot_;
  std::mt19937_64 hot_rng_;
  Timestamp t_events_ = 0;
  Duration step_;
  std::size_t renders_ = 0;

  // frame, IMU and ground-truth clocks
  std::size_t next_frame_ = 0, next_imu_ = 0, next_gt_ = 0;
  Duration exposure_;  // the next frame's
  std::optional<AutoExposure> auto_exposure_;
  Eigen::Vector3d gyro_bias_, acc_bias_;
};

}  // namespace efio::sim
