#include "efio/plugins/sim/simulator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>

#include "efio/camera/davis_ijrr17.hpp"
#include "efio/imu/noise.hpp"

namespace efio::sim {

camera::Rig defaultSimRig() {
  Eigen::Matrix4d T;
  T << 0.999905117246, -0.0122374970355, 0.00632456886338, 0.00674696422488,  //
      0.0121780171243, 0.999882045134, 0.00935904469797, 0.0007279224709,    //
      -0.00643835413146, -0.00928113597812, 0.99993620202, 0.0342573613538,  //
      0.0, 0.0, 0.0, 1.0;
  camera::Rig rig;
  rig.label = "efio-sim DAVIS240C";
  rig.cameras.push_back({"davis", camera::davisIjrr17(), SE3(T)});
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
  const std::size_t n = static_cast<std::size_t>(camera.width()) * static_cast<std::size_t>(camera.height());
  rx_.resize(n);
  ry_.resize(n);
  rz_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f r = Eigen::Vector3f(table.bx()[i], table.by()[i], 1.0f).normalized();
    rx_[i] = r.x();
    ry_[i] = r.y();
    rz_[i] = r.z();
  }
  for (auto* v : {&t_, &u_, &v_, &cos_, &dx_, &dy_, &dz_}) v->resize(n);
  object_.resize(n);
}

namespace {
// 0 below -w/2, 1 above w/2, a cubic smoothstep between.
double smoothStep(double x, double w) {
  const double s = std::clamp(x / std::max(w, 1e-12) + 0.5, 0.0, 1.0);
  return s * s * (3 - 2 * s);
}
}  // namespace

void Renderer::setBrightColumns(double x0, double gain, double ramp_px) {
  column_gain_.resize(static_cast<std::size_t>(camera_.width()));
  for (std::size_t x = 0; x < column_gain_.size(); ++x)
    column_gain_[x] = static_cast<float>(1.0 + (gain - 1.0) * smoothStep(static_cast<double>(x) - x0, ramp_px));
}

void Renderer::setBrightHalfSpace(const Eigen::Vector3d& point, const Eigen::Vector3d& normal, double gain, double ramp_m) {
  half_space_ = HalfSpace{point, normal.normalized(), gain, ramp_m};
}

// Ray casting in passes over all pixels (one per object), in float on contiguous arrays so
// the compiler vectorises the geometry; texture sampling is the only scalar pass.
void Renderer::render(const SE3& T_W_C, double illumination, bool hdr, float* radiance, float* depth) const {
  const std::size_t n = rx_.size();
  const Eigen::Matrix3d R = T_W_C.rotationMatrix();
  const Eigen::Vector3d o = T_W_C.translation();
  constexpr float kInf = std::numeric_limits<float>::infinity();
  std::fill(t_.begin(), t_.end(), kInf);
  std::fill(object_.begin(), object_.end(), -1);
  const float* rx = rx_.data();
  const float* ry = ry_.data();
  const float* rz = rz_.data();
  float* t = t_.data();
  float* uu = u_.data();
  float* vv = v_.data();
  float* cs = cos_.data();
  int* obj = object_.data();

  const auto& rects = scene_.rectangles;
  for (std::size_t k = 0; k < rects.size(); ++k) {
    const Rectangle& r = rects[k];
    // In the camera frame: denom = n·d, t = n·(corner − o)/denom, u = (o − corner)·u_axis + t (u_axis·d).
    const Eigen::Vector3f nC = (R.transpose() * r.normal()).cast<float>();
    const Eigen::Vector3f uC = (R.transpose() * r.u_axis).cast<float>();
    const Eigen::Vector3f vC = (R.transpose() * r.v_axis).cast<float>();
    const float num = static_cast<float>(r.normal().dot(r.corner - o));
    const float u0 = static_cast<float>((o - r.corner).dot(r.u_axis)), v0 = static_cast<float>((o - r.corner).dot(r.v_axis));
    const float w = static_cast<float>(r.width), h = static_cast<float>(r.height);
    const int id = static_cast<int>(k);
    for (std::size_t i = 0; i < n; ++i) {
      const float denom = nC.x() * rx[i] + nC.y() * ry[i] + nC.z() * rz[i];
      const float ti = num / denom;
      const float ui = u0 + ti * (uC.x() * rx[i] + uC.y() * ry[i] + uC.z() * rz[i]);
      const float vi = v0 + ti * (vC.x() * rx[i] + vC.y() * ry[i] + vC.z() * rz[i]);
      const bool hit = (ti > 1e-4f) & (ti < t[i]) & (ui >= 0) & (vi >= 0) & (ui <= w) & (vi <= h);  // no branches
      t[i] = hit ? ti : t[i];
      uu[i] = hit ? ui : uu[i];
      vv[i] = hit ? vi : vv[i];
      cs[i] = hit ? std::abs(denom) : cs[i];
      obj[i] = hit ? id : obj[i];
    }
  }
  const auto& boxes = scene_.boxes;
  if (!boxes.empty()) {
    const Eigen::Matrix3f Rf = R.cast<float>();
    for (std::size_t i = 0; i < n; ++i) {  // world ray directions
      dx_[i] = Rf(0, 0) * rx[i] + Rf(0, 1) * ry[i] + Rf(0, 2) * rz[i];
      dy_[i] = Rf(1, 0) * rx[i] + Rf(1, 1) * ry[i] + Rf(1, 2) * rz[i];
      dz_[i] = Rf(2, 0) * rx[i] + Rf(2, 1) * ry[i] + Rf(2, 2) * rz[i];
    }
    const float* d[3] = {dx_.data(), dy_.data(), dz_.data()};
    for (std::size_t k = 0; k < boxes.size(); ++k) {
      const Box& b = boxes[k];
      float lo[3], hi[3];
      for (int a = 0; a < 3; ++a) {
        lo[a] = static_cast<float>(b.center[a] - b.half_size[a] - o[a]);
        hi[a] = static_cast<float>(b.center[a] + b.half_size[a] - o[a]);
      }
      const int id = static_cast<int>(rects.size() + k);
      for (std::size_t i = 0; i < n; ++i) {
        float t_near = -kInf, t_far = kInf;
        int face = 0;
        for (int a = 0; a < 3; ++a) {
          const float inv = 1.0f / d[a][i];
          const float t0 = std::min(lo[a] * inv, hi[a] * inv), t1 = std::max(lo[a] * inv, hi[a] * inv);
          face = t0 > t_near ? a : face;
          t_near = std::max(t_near, t0);
          t_far = std::min(t_far, t1);
        }
        if (!(t_near <= t_far && t_near > 1e-4f && t_near < t[i])) continue;
        const int a1 = (face + 1) % 3, a2 = (face + 2) % 3;
        // in-face coordinates, offset per face and box so each face shows another patch
        t[i] = t_near;
        uu[i] = t_near * d[a1][i] - lo[a1] + 10.0f * static_cast<float>(face);
        vv[i] = t_near * d[a2][i] - lo[a2] + 3.0f * static_cast<float>(k);
        cs[i] = std::abs(d[face][i]);
        obj[i] = id;
      }
    }
  }
  // Shading: albedo from the texture at the footprint of the pixel.
  const bool spots = hdr && !scene_.spotlights.empty();
  const float pa = static_cast<float>(pixel_angle_), illum = static_cast<float>(illumination);
  for (std::size_t i = 0; i < n; ++i) {
    if (obj[i] < 0) {
      radiance[i] = scene_.background_albedo * illum;
      if (depth) depth[i] = kInf;
      if (!column_gain_.empty()) radiance[i] *= column_gain_[i % column_gain_.size()];
      continue;
    }
    const std::size_t id = static_cast<std::size_t>(obj[i]);
    const int tex = id < rects.size() ? rects[id].texture : boxes[id - rects.size()].texture;
    const float footprint = t[i] * pa / std::max(cs[i], 0.2f);
    float L = scene_.textures[static_cast<std::size_t>(tex)].sample(uu[i], vv[i], footprint) * illum;
    if (spots || half_space_) {
      const Eigen::Vector3d p = o + static_cast<double>(t[i]) * (R * Eigen::Vector3d(rx[i], ry[i], rz[i]));
      if (spots) L *= static_cast<float>(scene_.spotlightGain(p));
      if (half_space_) {
        const HalfSpace& h = *half_space_;
        L *= static_cast<float>(1.0 + (h.gain - 1.0) * smoothStep((p - h.point).dot(h.normal), h.ramp));
      }
    }
    radiance[i] = L;
    if (!column_gain_.empty()) radiance[i] *= column_gain_[i % column_gain_.size()];
    if (depth) depth[i] = t[i] * rz[i];  // z in the camera frame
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
    : params_(std::move(params)), rng_(params_.seed), step_(params_.events.min_step), exposure_(params_.frames.exposure) {
  const auto& p = params_;
  if (p.rig.cameras.empty()) throw ConfigError("SimSource: the rig has no camera");
  if (!(p.trajectory.duration > 0)) throw ConfigError("SimSource: duration must be positive");
  if (!(p.events.contrast > 0) || p.events.contrast_sigma < 0) throw ConfigError("SimSource: invalid contrast threshold");
  if (!(p.events.bandwidth_hz >= 0)) throw ConfigError("SimSource: the pixels' bandwidth must be at least 0 Hz");
  if (p.events.hot_pixels < 0 || (p.events.hot_pixels > 0 && !(p.events.hot_rate_min > 0 && p.events.hot_rate_max >= p.events.hot_rate_min)))
    throw ConfigError("SimSource: hot pixels need a count of at least 0 and rates 0 < min <= max");
  if (p.frames.enabled && (!(p.frames.rate > 0) || p.frames.exposure <= 0 || p.frames.exposure_samples < 1))
    throw ConfigError("SimSource: invalid frame rate or exposure");
  if (p.imu.enabled && !(p.imu.rate > 0)) throw ConfigError("SimSource: invalid IMU rate");
  if (p.frames.enabled && p.frames.auto_exposure.enabled) auto_exposure_.emplace(p.frames.auto_exposure);
  scene_ = makeScene(p.scene);
  const auto& cam = p.rig.cameras.front();
  renderer_ = std::make_unique<Renderer>(*scene_, cam.camera);
  const auto& il = p.illumination;
  if (il.bright != BrightRegion::None) {
    if (!(il.bright_fraction > 0 && il.bright_fraction < 1) || !(il.bright_gain > 0))
      throw ConfigError("SimSource: the bright region needs a fraction in (0, 1) and a positive gain");
    const double w = cam.camera.width();
    if (il.bright == BrightRegion::Image) {
      renderer_->setBrightColumns(w * (1.0 - il.bright_fraction), il.bright_gain, 6.0);
    } else {
      // The plane through the point the start view's column (1 − fraction)·width sees on
      // the scene's look-at depth, facing the view's right.
      const SE3 T_W_C0 = scene_->startCameraPose();
      const double d = (scene_->look_at - scene_->camera_position).norm();
      const double x_n = (w * (1.0 - il.bright_fraction) - cam.camera.cx()) / cam.camera.fx();
      renderer_->setBrightHalfSpace(T_W_C0 * Eigen::Vector3d(x_n * d, 0, d), T_W_C0.so3() * Eigen::Vector3d::UnitX(),
                                    il.bright_gain, 0.03);
    }
  }
  TrajectoryParams tp = p.trajectory;
  tp.seed = p.seed;
  // The body pose that puts the camera at the scene's start pose.
  const SE3 T_W_B0 = scene_->startCameraPose() * cam.T_B_C.inverse();
  trajectory_ = std::make_unique<Trajectory>(T_W_B0, tp);
  end_ = secondsToNs(tp.duration);

  info_.name = "efio-sim:" + scene_->name;
  info_.width = cam.camera.width();
  info_.height = cam.camera.height();
  info_.has_events = p.events.enabled;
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
  hot_rng_.seed(p.seed ^ 0x686f74ULL);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int k = 0; k < p.events.hot_pixels; ++k) {
    HotPixel h{};
    h.x = static_cast<std::uint16_t>(std::uniform_int_distribution<int>(0, info_.width - 1)(hot_rng_));
    h.y = static_cast<std::uint16_t>(std::uniform_int_distribution<int>(0, info_.height - 1)(hot_rng_));
    h.polarity = (hot_rng_() & 1) != 0;
    const double rate = p.events.hot_rate_min * std::pow(p.events.hot_rate_max / p.events.hot_rate_min, unit(hot_rng_));
    h.period_ns = 1e9 / rate;
    h.next = static_cast<Timestamp>(unit(hot_rng_) * h.period_ns);
    hot_.push_back(h);
  }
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

// The pixels' low-pass, over a step in which the rendered input is taken as constant:
// `after` holds the input rendered at the step's end and gets the filtered value.
void SimSource::lowPass(const std::vector<float>& before, std::vector<float>& after, Duration dt) const {
  const float eps = static_cast<float>(params_.events.log_eps);
  const float k = static_cast<float>(-2.0 * std::numbers::pi * params_.events.bandwidth_hz * nsToSeconds(dt));
  for (std::size_t i = 0; i < after.size(); ++i) {
    const float radiance = std::max(std::exp(after[i]) - eps, 0.0f);
    const float a = 1.0f - std::exp(k * radiance);
    after[i] = before[i] + a * (after[i] - before[i]);
  }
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
    if (ep.bandwidth_hz > 0) lowPass(log_prev_, log_next_, t1 - t_events_);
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
    // Hot pixels: each period jittered by ±50 %, whatever the light and the refractory.
    for (HotPixel& h : hot_)
      for (; h.next < t1; h.next += static_cast<Timestamp>(h.period_ns * (0.5 + std::uniform_real_distribution<double>(0, 1)(hot_rng_))))
        step_events.push_back({(h.next + 500) / 1000 * 1000, h.x, h.y, h.polarity});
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
  const Duration e = exposure_;
  for (int j = 0; j < fp.exposure_samples; ++j) {
    const Timestamp t = tc - e / 2 + (2 * j + 1) * e / (2 * fp.exposure_samples);
    renderer_->render(cameraPose(t), illumination(t), params_.illumination.hdr, scratch_.data());
    ++renders_;
    for (std::size_t i = 0; i < n; ++i) sum[i] += scratch_[i];
  }
  Frame f;
  f.t = tc;
  f.exposure = e;
  f.image = cv::Mat(info_.height, info_.width, CV_8UC1);
  std::normal_distribution<double> noise(0.0, fp.read_noise);
  auto* px = f.image.ptr<std::uint8_t>();
  const double gain = fp.gain * (static_cast<double>(e) / static_cast<double>(fp.exposure));
  for (std::size_t i = 0; i < n; ++i) {
    const double dn = 255.0 * gain * sum[i] / fp.exposure_samples + noise(rng_);
    px[i] = static_cast<std::uint8_t>(std::clamp(std::lround(dn), 0L, 255L));
  }
  if (auto_exposure_) {
    const double longest_us = 1e6 / fp.rate;
    if (const auto next = auto_exposure_->update(f.image, 1e-3 * static_cast<double>(e)))
      exposure_ = secondsToNs(1e-6 * std::min(*next, longest_us));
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
  if (params_.events.enabled) eventsUntil(b1, b.events);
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
      if (tc >= b1 || tc + exposure_ / 2 > end_) break;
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
