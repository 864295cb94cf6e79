// efio_sim: writes a simulated sequence as an Event Camera Dataset folder (events.txt,
// imu.txt, images.txt + PNGs, groundtruth.txt as T_W_C, calib.txt), or as a ROS 2 bag
// folder (--format rosbag2 or mcap: the ECD topics, CDR in SQLite or MCAP), plus the true calibration as
// Kalibr camchain-imucam.yaml and imu.yaml; or as MVSEC-layout HDF5 (--format mvsec:
// DIR/NAME_data.hdf5 and NAME_gt.hdf5, NAME the folder's name).
//   efio_sim --scene boxes --motion 6dof --duration 15 --seed 3 --out DIR
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>

#include "common/progress.hpp"
#include "efio/io/calibration.hpp"
#include "efio/plugins/ecd/ecd_writer.hpp"
#ifdef EFIO_HAVE_ROSBAG2
#include "efio/plugins/rosbag2/rosbag2_writer.hpp"
#endif
#ifdef EFIO_HAVE_HDF5
#include "efio/plugins/hdf5/mvsec_writer.hpp"
#endif
#include "efio/plugins/sim/simulator.hpp"

namespace {

const char* kUsage = R"(usage: efio_sim --out DIR [options]
  --format ecd|rosbag2|mcap|mvsec  the dataset's format: ECD text (default), a ROS 2 bag
                           in SQLite (rosbag2) or in MCAP with Zstd chunks (mcap), whose DIR
                           must not exist yet, or MVSEC's HDF5 layout (DIR/NAME_data.hdf5
                           and NAME_gt.hdf5, NAME the folder's name)
  --scene NAME|FILE        poster (default), boxes, shapes, or a scene YAML file
  --motion KIND            6dof (default), translation, hover, hover-move (a hover that
                           ends in slow motion at --move-start), drift (a slow steady drift)
  --move-start S           hover-move: when the motion starts (default 7.5)
  --duration S             seconds (default 15)
  --static S               still time at the start (default 1.5)
  --seed N                 random seed (default 1): trajectory phases, noise, thresholds
  --speed F                scales the motion frequencies (default 1)
  --hdr                    light part of the scene 100x brighter (the scene's spotlights)
  --bright image|world     HDR as a large region: the right third of the view 100x brighter,
                           fixed on the sensor (image) or in the scene (world)
  --bright-gain G          the region's gain (default 100)
  --frame-gain G           frame DN = 255 G radiance (default 0.9; 0.15: dark frames)
  --exposure MS            frame exposure in ms (default 5; longer: more blur)
  --auto-exposure DN       frames under the DAVIS source's auto-exposure, aiming at a mean
                           of DN (the DAVIS default: 70); --exposure is the first frame's
  --frame-rate HZ          standard frames per second (default 24)
  --imu-rate HZ            IMU samples per second (default 1000)
  --lights-off T D         illumination x1/50 from T for D seconds
  --no-frames              events and IMU only
  --no-imu-noise           exact IMU samples (biases still applied)
  --time-offset S          camera-IMU time offset (IMU stamped t_cam + S)
  --contrast C             mean contrast threshold (default 0.25)
  --noise-rate R           background-activity events per pixel per second (default 0.1)
  --bandwidth HZ           the pixels' photoreceptor cut-off at radiance 1, proportional to
                           the radiance (default 0: ideal): in the dark events come late
  --hot-pixels N           N hot pixels, each firing one polarity at 0.1-5 kHz whatever the light
)";

// An ECD folder, a ROS 2 bag or MVSEC HDF5 files.
class DatasetWriter {
 public:
  DatasetWriter(const std::string& format, const std::string& out, int width, int height) {
    if (format == "ecd") {
      ecd_.emplace(out);
      return;
    }
    if (format == "mvsec") {
#ifdef EFIO_HAVE_HDF5
      const std::filesystem::path dir = std::filesystem::absolute(out).lexically_normal();
      std::filesystem::create_directories(dir);
      const std::string name = dir.filename().empty() ? dir.parent_path().filename().string() : dir.filename().string();
      mvsec_.emplace(dir / (name + "_data.hdf5"), width, height);
      return;
#else
      throw efio::ConfigError("efio_sim: --format mvsec, but efio was built without the hdf5 plugin (install libhdf5-dev)");
#endif
    }
#ifdef EFIO_HAVE_ROSBAG2
    efio::bag::Ros2BagWriterOptions o;
    if (format == "mcap") {
      o.storage = "mcap";
      o.compression = "zstd";
    }
    ros2_.emplace(out, width, height, o);
#else
    (void)width;
    (void)height;
    throw efio::ConfigError("efio_sim: --format " + format + ", but efio was built without the rosbag2 plugin (install libsqlite3-dev)");
#endif
  }
  void write(const efio::Batch& b) {
    if (ecd_) ecd_->write(b);
#ifdef EFIO_HAVE_HDF5
    if (mvsec_) mvsec_->write(b);
#endif
#ifdef EFIO_HAVE_ROSBAG2
    if (ros2_) ros2_->write(b);
#endif
  }
  void close() {
    if (ecd_) ecd_->close();
#ifdef EFIO_HAVE_HDF5
    if (mvsec_) mvsec_->close();
#endif
#ifdef EFIO_HAVE_ROSBAG2
    if (ros2_) ros2_->close();
#endif
  }

 private:
  std::optional<efio::ecd::EcdWriter> ecd_;
#ifdef EFIO_HAVE_HDF5
  std::optional<efio::hdf5::MvsecWriter> mvsec_;
#endif
#ifdef EFIO_HAVE_ROSBAG2
  std::optional<efio::bag::Ros2BagWriter> ros2_;
#endif
};

double number(const char* flag, const char* value) {
  char* end = nullptr;
  const double v = std::strtod(value, &end);
  if (end == value || *end != '\0') throw efio::ConfigError(std::string("efio_sim: ") + flag + " expects a number, got '" + value + "'");
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  efio::sim::SimParams p;
  std::string out, format = "ecd";
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> const char* {
        if (i + 1 >= argc) throw efio::ConfigError("efio_sim: " + a + " needs a value");
        return argv[++i];
      };
      if (a == "-h" || a == "--help") {
        std::fputs(kUsage, stdout);
        return 0;
      } else if (a == "--out") {
        out = value();
      } else if (a == "--format") {
        format = value();
        if (format != "ecd" && format != "rosbag2" && format != "mcap" && format != "mvsec")
          throw efio::ConfigError("efio_sim: --format is ecd, rosbag2, mcap or mvsec, not '" + format + "'");
      } else if (a == "--scene") {
        p.scene = value();
      } else if (a == "--motion") {
        p.trajectory.kind = efio::sim::motionFromString(value());
      } else if (a == "--duration") {
        p.trajectory.duration = number("--duration", value());
      } else if (a == "--static") {
        p.trajectory.static_duration = number("--static", value());
      } else if (a == "--seed") {
        p.seed = static_cast<unsigned>(number("--seed", value()));
      } else if (a == "--speed") {
        p.trajectory.frequency_scale = number("--speed", value());
      } else if (a == "--move-start") {
        p.trajectory.move_start = number("--move-start", value());
      } else if (a == "--hdr") {
        p.illumination.hdr = true;
      } else if (a == "--bright") {
        p.illumination.bright = efio::sim::brightRegionFromString(value());
      } else if (a == "--bright-gain") {
        p.illumination.bright_gain = number("--bright-gain", value());
      } else if (a == "--frame-gain") {
        p.frames.gain = number("--frame-gain", value());
      } else if (a == "--exposure") {
        p.frames.exposure = efio::secondsToNs(1e-3 * number("--exposure", value()));
      } else if (a == "--auto-exposure") {
        p.frames.auto_exposure.enabled = true;
        p.frames.auto_exposure.target = number("--auto-exposure", value());
      } else if (a == "--frame-rate") {
        p.frames.rate = number("--frame-rate", value());
      } else if (a == "--imu-rate") {
        p.imu.rate = number("--imu-rate", value());
        p.rig.imu.rate_hz = p.imu.rate;  // what the written IMU calibration says
      } else if (a == "--bandwidth") {
        p.events.bandwidth_hz = number("--bandwidth", value());
      } else if (a == "--hot-pixels") {
        const double n = number("--hot-pixels", value());
        if (!(n >= 0 && n <= 1e6) || n != std::floor(n)) throw efio::ConfigError("efio_sim: --hot-pixels expects a whole number of pixels");
        p.events.hot_pixels = static_cast<int>(n);
      } else if (a == "--noise-rate") {
        p.events.noise_rate = number("--noise-rate", value());
      } else if (a == "--lights-off") {
        p.illumination.lights_off_start = number("--lights-off", value());
        p.illumination.lights_off_duration = number("--lights-off", value());
      } else if (a == "--no-frames") {
        p.frames.enabled = false;
      } else if (a == "--no-imu-noise") {
        p.imu.noise = false;
      } else if (a == "--time-offset") {
        p.imu.time_offset_cam_imu = efio::secondsToNs(number("--time-offset", value()));
      } else if (a == "--contrast") {
        p.events.contrast = number("--contrast", value());
      } else {
        throw efio::ConfigError("efio_sim: unknown option '" + a + "' (see --help)");
      }
    }
    if (out.empty()) throw efio::ConfigError("efio_sim: --out DIR is required (see --help)");
    p.rig.time_offset_cam_imu = p.imu.time_offset_cam_imu;

    const auto start = std::chrono::steady_clock::now();
    efio::sim::SimSource sim(p);
    DatasetWriter writer(format, out, sim.info().width, sim.info().height);
    efio::examples::Progress progress("efio_sim", efio::nsToSeconds(sim.duration()));
    std::size_t events = 0, frames = 0, imu = 0;
    efio::Timestamp t = 0;
    while (auto batch = sim.next()) {
      events += batch->events.size();
      frames += batch->frames.size();
      imu += batch->imu.size();
      if (!batch->ground_truth.empty()) t = batch->ground_truth.back().t;
      writer.write(*batch);
      char suffix[96];
      std::snprintf(suffix, sizeof suffix, "%.1f/%.1f s  %zu events", efio::nsToSeconds(t), efio::nsToSeconds(sim.duration()), events);
      progress.update(efio::nsToSeconds(t), suffix);
    }
    writer.close();
    progress.finish();
    efio::io::writeEcdCalib(out + "/calib.txt", p.rig.cameras.front().camera);
    efio::io::writeKalibrRig(out + "/camchain-imucam.yaml", out + "/imu.yaml", p.rig);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double dur = efio::nsToSeconds(sim.duration());
    std::printf("efio_sim: %s, %.1f s: %zu events (%.2f M/s), %zu frames, %zu IMU samples, %zu renders; "
                "generated in %.1f s (%.2fx real time) -> %s\n",
                sim.info().name.c_str(), dur, events, events / dur * 1e-6, frames, imu, sim.renderCount(), secs,
                dur / secs, out.c_str());
  } catch (const efio::Error& e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
  return 0;
}
