#include "efio/plugins/sim/simulator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>

#include "efio/imu/noise.hpp"

namespace efio::sim {

camera::Rig defaultSimRig() {
  camera::Distortion d;
  d.type = camera::DistortionType::RadTan;
  d.k = {-0.38289915571515265, 0.18933636521343228, -0.0010024743349031492, -0.0005637766302076818, 0.0};
  Eigen::Matrix4d T;
  T << 0.999905117246, -0.0122374970355, 0.00632456886338, 0.00674696422488,  //
      0.0121780171243, 0.999882045134, 0.00935904469797, 0.0007279224709,    //
      -0.00643835413146, -0.00928113597812, 0.99993620202, 0.0342573613538,  //
      0.0, 0.0, 0.0, 1.0;
  camera::Rig rig;
  rig.label = "efio-sim DAVIS240C";
  rig.cameras.push_back({"davis", camera::Camera(240, 180, 199.37143467278824, 199.7078674353677, 133.75438071590816,
                                                 113.99216995027632, d),
                         SE3(T)});
  rig.imu.gyro_noise_density = 12.0e-4;
  rig.imu.acc_noise_density = 8.0e-3;
  rig.imu.gyro_random_walk = 2.0e-5;
  rig.imu.acc_random_walk = 3.0e-4;
  rig.imu.rate_hz = 1000.0;
  return rig;
}

// ---- Renderer ----------------------------------------------------------------------------

Renderer::Renderer(const Scene& scene, const camera::Camera& camera)
    : scene_(scene), camera_(camera), pixel_angle_(1.0 / std::max(camera.fx(), camera.fy())) {
  if (!scene.prepared()) throw ConfigError("Renderer: call Scene::validate() after building the scene");
  const camera::BearingTable table(camera);
  rays_C_.resize(static_cast<std::size_t>(camera.width()) * static_cast<std::size_t>(camera.height()));
  for (std::size_t i = 0; i < rays_C_.size(); ++i) rays_C_[i] = Eigen::Vector3f(table.bx()[i], table.by()[i], 1.0f).normalized();
}

void Renderer::render(const SE3& T_W_C, double illumination, bool hdr, float* radiance, float* depth) const {
  const Eigen::Matrix3d R = T_W_C.rotationMatrix();
  const Eigen::Vector3d o = T_W_C.translation();
  const bool spots = hdr && !scene_.spotlights.empty();
  for (std::size_t i = 0; i < rays_C_.size(); ++i) {
    const Eigen::Vector3d d = R * rays_C_[i].cast<double>();
    const Hit h = scene_.cast(o, d, pixel_angle_);
    double L = h.albedo * illumination;
    if (spots && std::isfinite(h.distance)) L *= scene_.spotlightGain(h.point);
    radiance[i] = static_cast<float>(L);
    if (depth) depth[i] = static_cast<float>(h.distance * rays_C_[i].z());  // z in the camera frame
  }
}

// ---- SimSource ---------------------------------------------------------------------------

namespace {
std::unique_ptr<Scene> makeScene(const std::string& name) {
  const auto names = builtinSceneNames();
  if (std::find(names.begin(), names.end(), name) != names.end()) return std::make_unique<Scene>(builtinScene(name));
  if (std::filesystem::exists(name)) return std::make_unique<Scene>(loadScene(name));
  throw ConfigError("unknown scene '" + name + "' (poster, boxes, shapes, or a YAML file)");
}
}  // namespace

SimSource::SimSource(SimParams params)
    : params_(std::move(params)), rng_(params_.seed), step_(params_.events.min_step) {
  const auto& p = params_;
  if (p.rig.cameras.empty()) throw ConfigError("SimSource: the rig has no camera");
  if (!(p.trajectory.duration > 0)) throw ConfigError("SimSource: duration must be positive");
  if (!(p.events.contrast > 0) || p.events.contrast_sigma < 0) throw ConfigError("SimSource: invalid contrast threshold");
  if (p.frames.enabled && (!(p.frames.rate > 0) || p.frames.exposure <= 0 || p.frames.exposure_samples < 1))
    throw ConfigError("SimSource: invalid frame rate or exposure");
  if (p.imu.enabled && !(p.imu.rate > 0)) throw ConfigError("SimSource: invalid IMU rate");
  scene_ = makeScene(p.scene);
  const auto& cam = p.rig.cameras.front();
  renderer_ = std::make_unique<Renderer>(*scene_, cam.camera);
  TrajectoryParams tp = p.trajectory;
  tp.seed = p.seed;
  // The body pose that puts the camera at the scene's start pose.
  const SE3 T_W_B0 = scene_->startCameraPose() * cam.T_B_C.inverse();
  trajectory_ = std::make_unique<Trajectory>(T_W_B0, tp);
  end_ = secondsToNs(tp.duration);

  info_.name = "efio-sim:" + scene_->name;
  info_.width = cam.camera.width();
  info_.height = cam.camera.height();
  info_.has_events = true;
  info_.has_imu = p.imu.enabled;
  info_.has_frames = p.frames.enabled;
  info_.has_ground_truth = true;

  const std::size_t n = static_cast<std::size_t>(info_.width) * static_cast<std::size_t>(info_.height);
  std::normal_distribution<float> c(static_cast<float>(p.events.contrast), static_cast<float>(p.events.contrast_sigma));
  c_on_.resize(n);
  c_off_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    c_on_[i] = std::max(0.05f, c(rng_));
    c_off_[i] = std::max(0.05f, c(rng_));
  }
  std::normal_distribution<double> g(0.0, 1.0);
  gyro_bias_ = p.imu.initial_gyro_bias_sigma * Eigen::Vector3d(g(rng_), g(rng_), g(rng_));
  acc_bias_ = p.imu.initial_acc_bias_sigma * Eigen::Vector3d(g(rng_), g(rng_), g(rng_));
  last_event_.assign(n, INT64_MIN / 2);
  renderLog(0, log_prev_);
  ref_ = log_prev_;
}

SimSource::~SimSource() = default;

SE3 SimSource::cameraPose(Timestamp t) const {
  return trajectory_->at(t).T_W_B * params_.rig.cameras.front().T_B_C;
}

double SimSource::illumination(Timestamp t) const {
  const auto& il = params_.illumination;
  if (il.lights_off_start < 0 || il.lights_off_duration <= 0) return 1.0;
  const double s = nsToSeconds(t), a = il.lights_off_start, b = a + il.lights_off_duration, r = il.switch_duration;
  // fraction of "off": ramps 0 -> 1 over [a, a + r] and 1 -> 0 over [b, b + r]
  double off = 0.0;
  if (s >= a && s < b) off = r > 0 ? std::min(1.0, (s - a) / r) : 1.0;
  if (s >= b && s < b + r) off = 1.0 - (s - b) / r;
  return std::exp(off * std::log(il.dim_factor));
}

void SimSource::renderLog(Timestamp t, std::vector<float>& out) {
  const std::size_t n = static_cast<std::size_t>(info_.width) * static_cast<std::size_t>(info_.height);
  out.resize(n);
  renderer_->render(cameraPose(t), illumination(t), params_.illumination.hdr, out.data());
  const float eps = static_cast<float>(params_.events.log_eps);
  for (float& v : out) v = std::log(v + eps);
  ++renders_;
}

void SimSource::eventsUntil(Timestamp t_end, EventArray& out) {
  const auto& ep = params_.events;
  const std::size_t n = log_prev_.size();
  const std::size_t edge_budget = static_cast<std::size_t>(ep.edge_fraction * static_cast<double>(n));
  const float max_change = static_cast<float>(ep.max_log_change);
  const double noise_scale = illumination(t_events_) < 0.5 ? 10.0 : 1.0;  // dark: noisier
  std::vector<Event> step_events;
  while (t_events_ < t_end) {
    const Timestamp t1 = std::min(t_events_ + step_, t_end);
    renderLog(t1, log_next_);
    // The change of the (1 - edge_fraction) quantile pixel, from a histogram of |ΔL|.
    constexpr int kBins = 64;
    std::array<std::size_t, kBins + 1> hist{};
    const float bin_scale = kBins / (4.0f * max_change);
    for (std::size_t i = 0; i < n; ++i) {
      const float d = std::abs(log_next_[i] - log_prev_[i]);
      ++hist[static_cast<std::size_t>(std::min(static_cast<float>(kBins), d * bin_scale))];
    }
    std::size_t above = 0;
    int q_bin = kBins;
    while (q_bin > 0 && above + hist[static_cast<std::size_t>(q_bin)] <= edge_budget) above += hist[static_cast<std::size_t>(q_bin--)];
    const float quantile = (static_cast<float>(q_bin) + 1.0f) / bin_scale;  // upper edge of its bin
    const Duration taken = t1 - t_events_;
    // Next step: aim the quantile pixel at 70 % of max_change (the change grows about
    // linearly with the step).
    const double ratio = 0.7 * max_change / std::max(quantile, 1e-6f);
    const Duration proposal = std::clamp(static_cast<Duration>(static_cast<double>(taken) * std::min(ratio, 2.0)),
                                         ep.min_step, ep.max_step);
    if (quantile > max_change && taken > ep.min_step) {
      step_ = std::min(proposal, taken / 2);  // too coarse: render again, closer
      continue;
    }
    // Threshold crossings, timestamps interpolated linearly in log intensity.
    step_events.clear();
    const double t0 = static_cast<double>(t_events_), span = static_cast<double>(t1 - t_events_);
    const int w = info_.width;
    for (std::size_t i = 0; i < n; ++i) {
      const float L0 = log_prev_[i], L1 = log_next_[i];
      const float dL = L1 - L0;
      if (dL == 0.0f) continue;
      float& ref = ref_[i];
      const bool on = dL > 0;
      const float c = on ? c_on_[i] : c_off_[i];
      while (on ? L1 - ref >= c : ref - L1 >= c) {
        ref += on ? c : -c;
        const double frac = std::clamp(static_cast<double>((ref - L0) / dL), 0.0, 1.0);
        const Timestamp t = (static_cast<Timestamp>(std::llround(t0 + frac * span)) + 500) / 1000 * 1000;  // 1 µs
        if (t - last_event_[i] < ep.refractory) continue;
        last_event_[i] = t;
        step_events.push_back({t, static_cast<std::uint16_t>(static_cast<int>(i) % w),
                               static_cast<std::uint16_t>(static_cast<int>(i) / w), on});
      }
    }
    // Background activity: Poisson in space and time.
    const double expected = ep.noise_rate * noise_scale * static_cast<double>(n) * nsToSeconds(t1 - t_events_);
    const int noise = std::poisson_distribution<int>(expected)(rng_);
    for (int k = 0; k < noise; ++k) {
      const std::size_t i = std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_);
      const Timestamp t = (t_events_ + static_cast<Timestamp>(std::uniform_real_distribution<double>(0, span)(rng_)) + 500) / 1000 * 1000;
      step_events.push_back({t, static_cast<std::uint16_t>(static_cast<int>(i) % w),
                             static_cast<std::uint16_t>(static_cast<int>(i) / w), (rng_() & 1) != 0});
    }
    std::stable_sort(step_events.begin(), step_events.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
    out.insert(out.end(), step_events.begin(), step_events.end());

    std::swap(log_prev_, log_next_);
    t_events_ = t1;
    if (t1 < t_end || proposal < step_) step_ = proposal;  // a batch end cut the step short: keep it
  }
}

Frame SimSource::frameAt(Timestamp tc) {
  const auto& fp = params_.frames;
  const std::size_t n = log_prev_.size();
  scratch_.resize(n);
  std::vector<double> sum(n, 0.0);
  for (int j = 0; j < fp.exposure_samples; ++j) {
    const Timestamp t = tc - fp.exposure / 2 + (2 * j + 1) * fp.exposure / (2 * fp.exposure_samples);
    renderer_->render(cameraPose(t), illumination(t), params_.illumination.hdr, scratch_.data());
    ++renders_;
    for (std::size_t i = 0; i < n; ++i) sum[i] += scratch_[i];
  }
  Frame f;
  f.t = tc;
  f.exposure = fp.exposure;
  f.image = cv::Mat(info_.height, info_.width, CV_8UC1);
  std::normal_distribution<double> noise(0.0, fp.read_noise);
  auto* px = f.image.ptr<std::uint8_t>();
  for (std::size_t i = 0; i < n; ++i) {
    const double dn = 255.0 * fp.gain * sum[i] / fp.exposure_samples + noise(rng_);
    px[i] = static_cast<std::uint8_t>(std::clamp(std::lround(dn), 0L, 255L));
  }
  return f;
}

ImuSample SimSource::imuSample(Timestamp stamp) {
  const auto& ip = params_.imu;
  const Timestamp t_true = stamp - ip.time_offset_cam_imu;
  const Kinematics k = trajectory_->at(t_true);
  ImuSample s;
  s.t = stamp;
  s.acc = k.T_W_B.so3().inverse() * (k.a_W - imu::gravityWorld()) + acc_bias_;
  s.gyro = k.omega_B + gyro_bias_;
  if (ip.noise) {
    const auto d = imu::discretize(params_.rig.imu, 1.0 / ip.rate);
    std::normal_distribution<double> g(0.0, 1.0);
    s.acc += d.acc_sigma * Eigen::Vector3d(g(rng_), g(rng_), g(rng_));
    s.gyro += d.gyro_sigma * Eigen::Vector3d(g(rng_), g(rng_), g(rng_));
    acc_bias_ += d.acc_bias_sigma * Eigen::Vector3d(g(rng_), g(rng_), g(rng_));
    gyro_bias_ += d.gyro_bias_sigma * Eigen::Vector3d(g(rng_), g(rng_), g(rng_));
  }
  return s;
}

std::optional<Batch> SimSource::next() {
  if (batch_start_ >= end_) return std::nullopt;
  const Timestamp b0 = batch_start_, b1 = std::min(end_, batch_start_ + params_.batch_duration);
  Batch b;
  eventsUntil(b1, b.events);
  if (params_.imu.enabled) {
    const double period = 1e9 / params_.imu.rate;
    for (;;) {
      const Timestamp stamp = static_cast<Timestamp>(std::llround(static_cast<double>(next_imu_) * period));
      if (stamp >= b1 && !(b1 == end_ && stamp == end_)) break;
      b.imu.push_back(imuSample(stamp));
      ++next_imu_;
    }
  }
  if (params_.frames.enabled) {
    const double period = 1e9 / params_.frames.rate;
    for (;;) {
      const Timestamp tc = static_cast<Timestamp>(std::llround((static_cast<double>(next_frame_) + 0.5) * period));
      if (tc >= b1 || tc + params_.frames.exposure / 2 > end_) break;
      b.frames.push_back(frameAt(tc));
      ++next_frame_;
    }
  }
  for (;;) {
    const Timestamp t = static_cast<Timestamp>(next_gt_) * params_.ground_truth_period;
    if (t >= b1 && !(b1 == end_ && t == end_)) break;
    b.ground_truth.push_back({t, cameraPose(t)});
    ++next_gt_;
  }
  batch_start_ = b1;
  (void)b0;
  return b;
}

}  // namespace efio::sim
