// efio_run: the estimator on a dataset (or the built-in simulated sequence), with the
// accuracy against ground truth, the speed, and pictures.
//   efio_run [--dataset PATH] [--mode efi|ei|fi|all] [--calib FILE [--imu FILE]]
//            [--params FILE.yaml] [--out DIR] [--threads N] [--print-params]
//   efio_run --live davis --calib FILE [--serial S] [--mode efi|ei|fi]   (Ctrl-C stops)
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>
#include <thread>

#include "common/process.hpp"
#include "common/open_dataset.hpp"
#include "common/options.hpp"
#include "common/plot.hpp"
#include "common/progress.hpp"
#include "efio/core/memory_source.hpp"
#include "efio/core/prefetch_source.hpp"
#include "efio/core/slice_source.hpp"
#include "efio/estimator/diagnostics.hpp"
#include "efio/estimator/params_io.hpp"
#include "efio/estimator/run.hpp"
#include "efio/eval/metrics.hpp"
#include "efio/io/calibration.hpp"
#include "efio/io/trajectory.hpp"
#include "efio/plugins/davis/davis_source.hpp"
#include "efio/plugins/sim/simulator.hpp"
#include "efio/plugins/sim/suite.hpp"

namespace fs = std::filesystem;
using namespace efio;

namespace {

const char* kUsage = R"(usage: efio_run [options]
  --dataset PATH     an ECD folder, an AEDAT, RAW or HDF5 file, a ROS 1 or 2 bag (default: the built-in simulated sequence)
  --live davis       the live DAVIS camera (needs --calib; one mode, default efi; Ctrl-C stops);
                     prints each pose as "t px py pz qx qy qz qw" on stdout
  --serial S         with --live: the camera's serial number, when several are plugged in
  --mode M           efi (events+frames+IMU), ei, fi, or all (default: all)
  --calib FILE       Kalibr camchain-imucam YAML, ze rig YAML or ECD calib.txt
                     (default: the dataset's camchain-imucam.yaml + imu.yaml, else calib.txt)
  --imu FILE         Kalibr imu.yaml (default: imu.yaml beside the camchain)
  --imu-range G,DPS  the IMU's full scale, e.g. 8,1000 (an AEDAT 2.0 file whose header does not say)
  --width W, --height H  the sensor size where the data does not say (a RAW file without it, DSEC's events.h5)
  --events-topic T, --imu-topic T, --image-topic T, --pose-topic T
                     a ROS bag's topics (default: the ECD names, else the bag's one topic of the type)
  --params FILE      YAML overrides of estimator parameters (see --print-params)
  --out DIR          output folder (default: efio_out)
  --threads N        1: everything on one thread; 2: the backend on its own thread as well
                     (outputs one frame later). Default, on 2 cores or more: a recording read
                     ahead and the two frontends side by side, the same output as 1
  --start T          run on the data from T s after its first measurement (a start in motion)
  --duration D       and for D s only (default: to the end)
  --sim-duration S   length of the built-in sequence in seconds (default 10)
  --sim-scene NAME   its scene: poster, boxes, shapes or a scene YAML (default poster)
  --sim-motion M     its motion: 6dof, translation or hover (default 6dof)
  --sim-lights-off T,D  lights off from T for D seconds
  --sim-hdr          HDR spotlights (parts of the scene 100x brighter)
  --sim-seed N       the simulation's seed (trajectory, noise; efio_suite --seeds prints them)
  --sim-case NAME    a sequence of the hard-conditions suite (efio_suite --list), instead of the above
  --print-params     print every parameter with its default and exit
)";

std::atomic<bool> g_stop{false};
extern "C" void onSignal(int) { g_stop = true; }

struct Options {
  std::string dataset, mode = "all", calib, imu, params, out = "efio_out", live, serial;
  int threads = 0;  // 0: the default (above)
  double sim_duration = 10.0;
  std::optional<unsigned> sim_seed;
  double start = 0, duration = 0;  // the slice of the data run on (duration 0: to the end)
  examples::DatasetOptions dataset_options;
  std::string sim_scene = "poster", sim_motion = "6dof", sim_case;
  double lights_off_start = -1, lights_off_duration = 0;
  bool sim_hdr = false;
};

// What a mode reads of a recording: F+I skips the events, E+I the frames' images (it keeps
// their timestamps: its clock). The estimate is the same, with less to read.
examples::DatasetOptions readFor(examples::DatasetOptions d, bool events, bool frames) {
  d.read_events = d.read_events && events;
  d.decode_frames = d.decode_frames && frames;
  return d;
}

// Whether the run spreads over two cores (see --threads): the recording read ahead, the
// frontends side by side.
bool usesTwoCores(const Options& o) { return o.threads == 2 || (o.threads == 0 && std::thread::hardware_concurrency() >= 2); }

struct ModeReport {
  std::string mode;
  estimator::RunResult run;
  std::optional<eval::Metrics> metrics;
  double run_seconds = 0;      // estimator::run as a whole: reading and synchronising the data too
  double outputs_seconds = 0;  // the evaluation, the files and the pictures
};

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// `sensor`: the data's sensor size, the size of a calib.txt (which has none) when known.
camera::Rig datasetRig(const Options& o, const SourceInfo& sensor) {
  const auto size = sensor.width > 0 ? std::pair{sensor.width, sensor.height} : std::pair{240, 180};
  if (!o.calib.empty()) return io::readRig(o.calib, o.imu.empty() ? std::nullopt : std::optional<std::string>(o.imu), size);
  const fs::path d = fs::is_directory(o.dataset) ? fs::path(o.dataset) : fs::path(o.dataset).parent_path();
  if (fs::exists(d / "camchain-imucam.yaml")) return io::readRig((d / "camchain-imucam.yaml").string());
  if (fs::exists(d / "calib.txt")) return io::readRig((d / "calib.txt").string(), std::nullopt, size);
  throw ConfigError(o.dataset + ": no calibration found (give --calib; the folder has no camchain-imucam.yaml or calib.txt)");
}

// The built-in sequence, simulated once and replayed for every mode.
struct Recorded {
  SourceInfo info;
  Batch all;
  camera::Rig rig;
};
Recorded simulate(const Options& o) {
  sim::SimParams p;
  p.trajectory.duration = o.sim_duration;
  p.scene = o.sim_scene;
  p.trajectory.kind = sim::motionFromString(o.sim_motion);
  p.illumination.hdr = o.sim_hdr;
  p.illumination.lights_off_start = o.lights_off_start;
  p.illumination.lights_off_duration = o.lights_off_duration;
  if (!o.sim_case.empty()) p = sim::suiteCase(o.sim_case, o.sim_duration).params;
  if (o.sim_seed) p.seed = *o.sim_seed;
  sim::SimSource s(p);
  examples::Progress progress("simulating", o.sim_duration);
  Recorded r{s.info(), readAll(s, [&](const Batch& b) {
               if (!b.imu.empty()) progress.update(nsToSeconds(b.imu.back().t));
             }),
             p.rig};
  progress.finish(std::to_string(r.all.events.size()) + " events");
  return r;
}

template <class C>
ModeReport runMode(Source& source, const camera::Rig& rig, const Options& o, double expected) {
  estimator::Params<C> p;
  if (!o.params.empty()) estimator::applyParams(o.params, p);
  p.backend_thread = o.threads > 1;
  p.parallel_frontends = usesTwoCores(o);
  examples::Progress progress(std::string("mode ") + C::name, expected);
  estimator::RunOptions ro;
  ro.expected_duration = expected;
  if (o.live.empty()) ro.progress = [&](double done, double) { progress.update(done); };
  else
    ro.on_output = [](const estimator::Output& x) {
      const auto& p = x.T_W_C.translation();
      const auto& q = x.T_W_C.quaternion();
      std::printf("%.9f %.6f %.6f %.6f %.6f %.6f %.6f %.6f\n", nsToSeconds(x.t), p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
      std::fflush(stdout);
    };
  const auto t0 = std::chrono::steady_clock::now();
  ModeReport r{C::name, estimator::run<C>(source, rig, p, ro), std::nullopt};
  r.run_seconds = secondsSince(t0);
  progress.finish();
  if (!r.run.ground_truth.empty() && r.run.estimate.size() >= 2) {
    try {
      r.metrics = eval::evaluate(r.run.ground_truth, r.run.estimate, {.new_gauges = r.run.new_gauges});
    } catch (const Error& e) {
      std::cerr << "efio_run: mode " << C::name << ": no metrics: " << e.what() << '\n';
    }
  }
  return r;
}

void writeRpg(const std::string& path, const Trajectory& t, const char* header) {
  std::ofstream out(path);
  if (!out) throw FileError(path, "cannot write file");
  out << "# " << header << '\n' << std::fixed << std::setprecision(9);
  for (const auto& s : t) {
    const auto& p = s.pose.translation();
    const auto& q = s.pose.quaternion();
    out << nsToSeconds(s.t) << ' ' << p.x() << ' ' << p.y() << ' ' << p.z() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z()
        << ' ' << q.w() << '\n';
  }
}

double mean(double total, std::size_t n) { return n ? total / static_cast<double>(n) : 0.0; }

void writeOutputs(const ModeReport& r, const fs::path& dir) {
  fs::create_directories(dir);
  const auto& run = r.run;
  io::writeTrajectory((dir / "trajectory.txt").string(), run.estimate, "t px py pz qx qy qz qw (T_W_C)");
  estimator::writeDiagnostics((dir / "diagnostics.csv").string(), run.outputs);
  {  // Tracks per sensor over time, and those agreeing with the IMU prediction.
    examples::Plot tracks("tracks per sensor", "time [s]", "tracks");
    const cv::Scalar colors[2] = {cv::Scalar(200, 90, 20), cv::Scalar(30, 140, 30)};
    const char* names[2] = {"events", "frames"};
    for (int s = 0; s < 2; ++s) {
      examples::Series all{std::string(names[s]) + ": tracks", {}, {}, colors[s]};
      examples::Series agree{std::string(names[s]) + ": agreeing with the IMU", {}, {}, colors[s] * 0.55};
      for (const auto& o : run.outputs) {
        all.x.push_back(nsToSeconds(o.t)), all.y.push_back(static_cast<double>(o.sensors[static_cast<std::size_t>(s)].tracks));
        agree.x.push_back(nsToSeconds(o.t)), agree.y.push_back(static_cast<double>(o.sensors[static_cast<std::size_t>(s)].agreeing));
      }
      if (std::any_of(all.y.begin(), all.y.end(), [](double v) { return v > 0; })) tracks.add(all), tracks.add(agree);
    }
    tracks.save((dir / "tracks.png").string());
  }
  const std::size_t n = run.outputs.size();
  {
    std::ofstream t(dir / "timing.json");
    t << std::setprecision(6) << "{\n  \"frames\": " << n << ",\n  \"data_seconds\": " << run.data_seconds
      << ",\n  \"wall_seconds\": " << run.wall_seconds << ",\n  \"real_time_factor\": " << run.data_seconds / std::max(1e-9, run.wall_seconds)
      << ",\n  \"mean_ms\": {\"event_frame\": " << 1e3 * mean(run.stats.total.event_frame, n)
      << ", \"events_frontend\": " << 1e3 * mean(run.stats.total.events_frontend, n)
      << ", \"frames_frontend\": " << 1e3 * mean(run.stats.total.frames_frontend, n)
      << ", \"backend\": " << 1e3 * mean(run.stats.total.backend, n) << "}\n}\n";
  }
  if (!r.metrics) return;
  const auto& m = *r.metrics;
  writeRpg((dir / "stamped_traj_estimate.txt").string(), run.estimate, "timestamp tx ty tz qx qy qz qw");
  writeRpg((dir / "stamped_groundtruth.txt").string(), run.ground_truth, "timestamp tx ty tz qx qy qz qw");
  std::ofstream(dir / "eval_cfg.yaml") << "align_type: se3\nalign_num_frames: -1\n";
  {
    std::ofstream j(dir / "metrics.json");
    j << std::setprecision(6) << "{\n  \"mode\": \"" << r.mode << "\",\n  \"poses\": " << m.poses << ",\n  \"distance_m\": " << m.distance
      << ",\n  \"mean_position_error_m\": " << m.mean_position_error << ",\n  \"mean_position_error_percent\": "
      << m.mean_position_error_percent << ",\n  \"mean_yaw_error_deg_per_m\": " << m.mean_yaw_error_deg_per_m
      << ",\n  \"ate_rmse_m\": " << m.ate_rmse << ",\n  \"reinitializations\": " << run.stats.reinitializations
      << ",\n  \"lost\": " << run.stats.lost << ",\n  \"gauges\": " << m.transforms.size() << ",\n  \"aligned_on_s\": [";
    for (std::size_t i = 0; i < m.aligned_on.size(); ++i) j << (i ? ", " : "") << '[' << m.aligned_on[i][0] << ", " << m.aligned_on[i][1] << ']';
    j << "],\n  \"new_gauges_s\": [";
    for (std::size_t i = 0; i < run.new_gauges.size(); ++i)
      j << (i ? ", " : "") << std::fixed << std::setprecision(9) << nsToSeconds(run.new_gauges[i]) << std::defaultfloat << std::setprecision(6);
    j << "],\n  \"relative_error_percent\": {";
    for (std::size_t i = 0; i < m.relative.size(); ++i) {
      std::vector<double> v = m.relative[i].errors;
      std::sort(v.begin(), v.end());
      j << (i ? ", " : "") << '"' << std::setprecision(3) << m.relative[i].length << "\": " << std::setprecision(6)
        << (v.empty() ? 0.0 : v[v.size() / 2]);
    }
    j << "}\n}\n";
  }
  // Pictures: top view, position error over distance, relative errors.
  const eval::Association a = eval::associate(run.ground_truth, run.estimate);
  examples::Series gt{"ground truth", {}, {}, cv::Scalar(40, 40, 40)}, est{std::string("efio ") + r.mode, {}, {}, cv::Scalar(200, 90, 20)};
  for (std::size_t i = 0; i < a.t.size(); ++i) {
    const Eigen::Vector3d e = m.transforms[m.gauge[i]].apply(a.est[i].translation());
    gt.x.push_back(a.gt[i].translation().x()), gt.y.push_back(a.gt[i].translation().y());
    est.x.push_back(e.x()), est.y.push_back(e.y());
  }
  char span[64];
  std::snprintf(span, sizeof span, "%.1f-%.1f s", m.aligned_on.front()[0], m.aligned_on.front()[1]);
  examples::Plot top(std::string("top view (SE(3)-aligned on ") + span + (m.transforms.size() > 1 ? ", each gauge on its own)" : ")"),
                     "x [m]", "y [m]", true);
  top.add(gt), top.add(est);
  top.save((dir / "trajectory_top.png").string());
  examples::Plot err("position error", "distance travelled [m]", "error [m]");
  err.add({"position error", m.distance_at, m.position_error, cv::Scalar(30, 30, 200)});
  err.save((dir / "position_error.png").string());
  std::vector<std::string> groups;
  std::vector<std::vector<double>> values;
  for (const auto& rel : m.relative) {
    std::ostringstream s;
    s << std::setprecision(2) << rel.length << " m";
    groups.push_back(s.str());
    values.push_back(rel.errors);
  }
  examples::Plot::boxes((dir / "relative_error.png").string(), "relative translation error", "sub-trajectory length",
                        "error [% of length]", groups, values);
}

void printTable(const std::vector<ModeReport>& reports) {
  std::printf("\n%-5s %6s %9s %10s %12s %9s %7s %7s %9s %9s %9s %9s\n", "mode", "poses", "dist [m]", "mean err %",
              "yaw [deg/m]", "ATE [m]", "reinit", "x RT", "evframe", "ev track", "fr track", "backend");
  for (const auto& r : reports) {
    const std::size_t n = r.run.outputs.size();
    const auto& t = r.run.stats.total;
    const double rt = r.run.data_seconds / std::max(1e-9, r.run.wall_seconds);
    if (r.metrics)
      std::printf("%-5s %6zu %9.3f %10.3f %12.3f %9.4f %7zu %7.1f", r.mode.c_str(), r.metrics->poses, r.metrics->distance,
                  r.metrics->mean_position_error_percent, r.metrics->mean_yaw_error_deg_per_m, r.metrics->ate_rmse,
                  r.run.stats.reinitializations, rt);
    else
      std::printf("%-5s %6zu %9s %10s %12s %9s %7zu %7.1f", r.mode.c_str(), n, "-", "-", "-", "-", r.run.stats.reinitializations, rt);
    std::printf(" %7.2fms %7.2fms %7.2fms %7.2fms\n", 1e3 * mean(t.event_frame, n), 1e3 * mean(t.events_frontend, n),
                1e3 * mean(t.frames_frontend, n), 1e3 * mean(t.backend, n));
  }
}

// The real-time factors as a user times them: the whole process, and each mode with the
// reading of its data and its outputs (the table's "x RT" is the estimator alone).
void printTiming(const std::vector<ModeReport>& reports, double process_seconds, double startup_seconds) {
  double data = 0, estimator = 0, run = 0, outputs = 0;
  std::printf("\n%-5s %12s %12s %12s %12s %10s\n", "mode", "estimator", "reading", "outputs", "mode total", "mode x RT");
  for (const auto& r : reports) {
    const double total = r.run_seconds + r.outputs_seconds;
    std::printf("%-5s %11.2fs %11.2fs %11.2fs %11.2fs %10.1f\n", r.mode.c_str(), r.run.wall_seconds,
                std::max(0.0, r.run_seconds - r.run.wall_seconds), r.outputs_seconds, total, r.run.data_seconds / std::max(1e-9, total));
    data += r.run.data_seconds, estimator += r.run.wall_seconds, run += r.run_seconds, outputs += r.outputs_seconds;
  }
  std::printf("process: %.2f s for %.1f s of data in %zu mode(s), %.1fx real time per mode (start-up %.2f s, estimator %.2f s, "
              "reading %.2f s, outputs %.2f s, opening or simulating the data %.2f s)\n",
              process_seconds, reports.empty() ? 0.0 : data / static_cast<double>(reports.size()), reports.size(),
              data / std::max(1e-9, process_seconds), startup_seconds, estimator, std::max(0.0, run - estimator), outputs,
              std::max(0.0, process_seconds - startup_seconds - run - outputs));
}

}  // namespace

int main(int argc, char** argv) {
  const auto start = std::chrono::steady_clock::now();
  const double startup = efio::examples::secondsSinceExec().value_or(0.0);  // loading the program, before main
  efio::examples::setUpProcess();
  try {
    Options o;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw ConfigError("" + a + " needs a value");
        return argv[++i];
      };
      if (a == "--dataset") o.dataset = value();
      else if (a == "--live") o.live = value();
      else if (a == "--serial") o.serial = value();
      else if (a == "--mode") o.mode = value();
      else if (a == "--calib") o.calib = value();
      else if (a == "--imu") o.imu = value();
      else if (a == "--imu-range") examples::parseImuRange(value(), o.dataset_options);
      else if (a == "--width" || a == "--height") {
        const int n = examples::number<int>(a, value());
        if (n <= 0) throw ConfigError(a + " takes a positive number of pixels");
        (a == "--width" ? o.dataset_options.width : o.dataset_options.height) = n;
      }
      else if (std::string* topic = examples::topicOption(a, o.dataset_options)) *topic = value();
      else if (a == "--params") o.params = value();
      else if (a == "--out") o.out = value();
      else if (a == "--threads") {
        o.threads = examples::number<int>(a, value());
        if (o.threads < 1 || o.threads > 2) throw ConfigError("--threads must be 1 or 2");
      }
      else if (a == "--sim-duration") o.sim_duration = examples::number<double>(a, value());
      else if (a == "--start") o.start = examples::number<double>(a, value());
      else if (a == "--sim-seed") o.sim_seed = examples::number<unsigned>(a, value());
      else if (a == "--duration") o.duration = examples::number<double>(a, value());
      else if (a == "--sim-scene") o.sim_scene = value();
      else if (a == "--sim-motion") o.sim_motion = value();
      else if (a == "--sim-hdr") o.sim_hdr = true;
      else if (a == "--sim-case") o.sim_case = value();
      else if (a == "--sim-lights-off") {
        const std::string v = value();
        const auto comma = v.find(',');
        if (comma == std::string::npos) throw ConfigError("--sim-lights-off takes START,DURATION in seconds");
        o.lights_off_start = examples::number<double>(a, v.substr(0, comma));
        o.lights_off_duration = examples::number<double>(a, v.substr(comma + 1));
      } else if (a == "--print-params") {
        estimator::Params<estimator::EventsFramesImu> p;
        estimator::printParams(std::cout, p);
        return 0;
      } else if (a == "--help" || a == "-h") {
        std::cout << kUsage;
        return 0;
      } else {
        throw ConfigError("unknown option '" + a + "' (see --help)");
      }
    }
    if (!o.live.empty()) {
      if (o.live != "davis") throw ConfigError("--live supports 'davis' only, not '" + o.live + "'");
      if (!o.dataset.empty()) throw ConfigError("give --live or --dataset, not both");
      if (o.calib.empty()) throw ConfigError("--live davis needs --calib (the camera's calibration file)");
      if (o.mode == "all") o.mode = "efi";  // a live stream is run once
    }
    if (o.mode != "all" && o.mode != "efi" && o.mode != "ei" && o.mode != "fi")
      throw ConfigError("--mode must be efi, ei, fi or all, not '" + o.mode + "'");
    if (!o.params.empty()) {  // fail before any work on a bad parameter file
      estimator::Params<estimator::EventsFramesImu> p;
      estimator::applyParams(o.params, p);
    }
    std::optional<Recorded> recorded;
    std::unique_ptr<Source> opened;  // the dataset, opened once for its sensor size; the first mode reads it
    const bool first_uses_events = o.mode != "fi", first_uses_frames = o.mode != "ei";
    const auto opened_with = readFor(o.dataset_options, first_uses_events, first_uses_frames);
    camera::Rig rig;
    if (!o.live.empty()) {
      std::signal(SIGINT, onSignal);
      std::signal(SIGTERM, onSignal);
      davis::DavisOptions d;
      d.serial = o.serial;
      d.stop = &g_stop;
      opened = std::make_unique<davis::DavisSource>(d);
      std::fprintf(stderr, "efio_run: live from %s; Ctrl-C stops\n", opened->info().name.c_str());
      rig = datasetRig(o, opened->info());
      for (const auto& w : rig.warnings) std::cerr << "efio_run: warning: " << w << '\n';
    } else if (o.dataset.empty()) {
      if (o.sim_duration < 4.0) throw ConfigError("--sim-duration must be at least 4 s");
      if (!o.sim_case.empty() && o.start == 0) o.start = sim::suiteCase(o.sim_case, o.sim_duration).start;  // a start in motion
      recorded = simulate(o);
      rig = recorded->rig;
    } else {
      opened = examples::openDataset(o.dataset, opened_with);
      rig = datasetRig(o, opened->info());
      for (const auto& w : rig.warnings) std::cerr << "efio_run: warning: " << w << '\n';
    }
    if (!(o.start >= 0) || !(o.duration >= 0)) throw ConfigError("--start and --duration must be seconds, 0 or more");
    if (!o.live.empty() && (o.start > 0 || o.duration > 0)) throw ConfigError("--start and --duration apply to recorded data, not --live");
    const auto slice = [&](std::unique_ptr<Source> s) -> std::unique_ptr<Source> {
      if (o.start == 0 && o.duration == 0) return s;
      return std::make_unique<SliceSource>(std::move(s), o.start, o.duration);
    };
    auto source = [&]<class C>() -> std::unique_ptr<Source> {
      if (recorded) return slice(std::make_unique<MemorySource>(recorded->info, recorded->all));
      const auto read = readFor(o.dataset_options, C::use_events, C::use_frames);
      const bool reuse = opened && read.read_events == opened_with.read_events && read.decode_frames == opened_with.decode_frames;
      auto s = slice(reuse ? std::move(opened) : examples::openDataset(o.dataset, read));
      opened.reset();
      // A recording is read on a thread of its own, ahead of the estimator, unless told to
      // use one thread or the machine has one core: the same batches in the same order, so
      // the same output. A live camera has its own reader.
      if (usesTwoCores(o) && o.live.empty()) s = std::make_unique<PrefetchSource>(std::move(s));
      const auto& info = s->info();
      for (std::size_t role : {camera::kEventCamera, camera::kStandardCamera}) {
        const auto& c = rig.camera(role).camera;
        if (info.width > 0 && (c.width() != info.width || c.height() != info.height))
          throw ConfigError(info.name + ": the sensor is " + std::to_string(info.width) + "x" + std::to_string(info.height) +
                            " but the calibration of camera '" + rig.camera(role).label + "' is " + std::to_string(c.width()) +
                            "x" + std::to_string(c.height()));
      }
      return s;
    };
    double expected = recorded ? std::max(0.0, o.sim_duration - o.start) : 0.0;
    if (o.duration > 0) expected = recorded ? std::min(expected, o.duration) : o.duration;
    std::vector<ModeReport> reports;
    auto one = [&]<class C>() {
      auto s = source.template operator()<C>();
      reports.push_back(runMode<C>(*s, rig, o, expected));
      if (const auto n = reports.back().run.dropped.invalid_imu)
        std::cerr << "efio_run: mode " << C::name << ": " << n << " IMU sample(s) rejected (non-finite or beyond 200 m/s², 40 rad/s)\n";
      if (const auto& stats = reports.back().run.stats; !stats.initialized_at)
        std::cerr << "efio_run: mode " << C::name << ": never initialised (" << stats.init_message << ")\n";
      else
        std::fprintf(stderr, "efio_run: mode %s: %s at t = %.3f s\n", C::name, stats.init_message.c_str(), nsToSeconds(*stats.initialized_at));
      if (const auto n = reports.back().run.stats.brightness_steps)
        std::cerr << "efio_run: mode " << C::name << ": " << n << " event window(s) of the light going out or on, not tracked\n";
      if (!reports.back().metrics && reports.back().run.ground_truth.empty())
        std::cerr << "efio_run: " << s->info().name << " has no ground truth: trajectory written, metrics omitted\n";
      const auto t0 = std::chrono::steady_clock::now();
      writeOutputs(reports.back(), fs::path(o.out) / C::name);
      reports.back().outputs_seconds = secondsSince(t0);
    };
    if (o.mode == "all" || o.mode == "efi") one.template operator()<estimator::EventsFramesImu>();
    if (o.mode == "all" || o.mode == "ei") one.template operator()<estimator::EventsImu>();
    if (o.mode == "all" || o.mode == "fi") one.template operator()<estimator::FramesImu>();
    printTable(reports);
    printTiming(reports, startup + secondsSince(start), startup);
    std::printf("\noutputs in %s/<mode>/\n", o.out.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "efio_run: " << e.what() << '\n';
    return 1;
  }
}
