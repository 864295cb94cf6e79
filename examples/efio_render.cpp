// efio_render: one event frame from an ECD events.txt, with or without motion compensation.
//   efio_render --events FILE --calib calib.txt [--from T0 --to T1 | --count N [--start T0]]
//               [--angular-velocity WX WY WZ] [--velocity VX VY VZ --depth Z] [--exact]
//               [--groundtruth groundtruth.txt] [--white N | --adaptive] --out frame.png
// The motion is constant over the window, in the camera frame (rad/s, m/s); events are
// warped to the time of the window's last event. Prints the number of events and the
// sharpness (variance) of the frame, and that of the same events without compensation.
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <string>

#include "efio/events/event_frame.hpp"
#include "efio/io/calibration.hpp"
#include "efio/io/trajectory.hpp"
#include "efio/plugins/ecd/line_parsers.hpp"
#include "efio/plugins/ecd/line_reader.hpp"
#include "efio/plugins/image/image_file.hpp"

namespace {

const char* kUsage = R"(usage: efio_render --events FILE --calib CALIB --out frame.png [options]
  --from T0 --to T1          the events with T0 <= t < T1 (seconds)
  --count N [--start T0]     N events (from T0, default the first event); default 15000
  --angular-velocity WX WY WZ  camera rotation rate, rad/s, camera frame
  --velocity VX VY VZ        camera velocity, m/s, camera frame (needs --depth)
  --groundtruth FILE         take the motion from camera poses T_W_C (t px py pz qx qy qz qw)
  --depth Z                  scene depth for the warp, m (default 2)
  --exact                    per-event pose and full camera model (default: fast path)
  --white N                  events per white pixel in the PNG (default 4)
  --adaptive                 scale the PNG by the 99th percentile instead
)";

double number(const std::string& flag, const char* text) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0') throw efio::ConfigError("efio_render: " + flag + " expects a number, got '" + text + "'");
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::string events_path, calib_path, out_path, groundtruth_path;
    std::optional<double> from, to, start;
    std::size_t count = 15000;
    Eigen::Vector3d omega = Eigen::Vector3d::Zero(), velocity = Eigen::Vector3d::Zero();
    double depth = 2.0, white = 4.0;
    bool exact = false, adaptive = false;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> const char* {
        if (i + 1 >= argc) throw efio::ConfigError("efio_render: " + a + " needs a value");
        return argv[++i];
      };
      if (a == "-h" || a == "--help") {
        std::fputs(kUsage, stdout);
        return 0;
      } else if (a == "--events") {
        events_path = value();
      } else if (a == "--calib") {
        calib_path = value();
      } else if (a == "--out") {
        out_path = value();
      } else if (a == "--from") {
        from = number(a, value());
      } else if (a == "--to") {
        to = number(a, value());
      } else if (a == "--start") {
        start = number(a, value());
      } else if (a == "--count") {
        count = static_cast<std::size_t>(number(a, value()));
      } else if (a == "--angular-velocity") {
        for (int k = 0; k < 3; ++k) omega[k] = number(a, value());
      } else if (a == "--velocity") {
        for (int k = 0; k < 3; ++k) velocity[k] = number(a, value());
      } else if (a == "--groundtruth") {
        groundtruth_path = value();
      } else if (a == "--depth") {
        depth = number(a, value());
      } else if (a == "--exact") {
        exact = true;
      } else if (a == "--white") {
        white = number(a, value());
      } else if (a == "--adaptive") {
        adaptive = true;
      } else {
        throw efio::ConfigError("efio_render: unknown option '" + a + "' (see --help)");
      }
    }
    if (events_path.empty() || calib_path.empty() || out_path.empty())
      throw efio::ConfigError("efio_render: --events, --calib and --out are required (see --help)");
    if (from.has_value() != to.has_value()) throw efio::ConfigError("efio_render: --from and --to go together");
    if (!(depth > 0.0)) throw efio::ConfigError("efio_render: --depth must be positive");
    if (std::filesystem::path(out_path).extension() != ".png")
      throw efio::ConfigError("efio_render: --out must name a .png file (the frame is written as PNG)");

    const auto rig = efio::io::readRig(calib_path);
    const auto& cam = rig.cameras.front().camera;
    // Read the window's events.
    efio::EventArray events;
    efio::ecd::LineReader reader(events_path);
    std::string_view line;
    const efio::Timestamp t_from = from ? efio::secondsToNs(*from) : (start ? efio::secondsToNs(*start) : INT64_MIN);
    const efio::Timestamp t_to = to ? efio::secondsToNs(*to) : INT64_MAX;
    while (reader.next(line)) {
      efio::Event e;
      const auto err = efio::ecd::parseEventLine(line, cam.width(), cam.height(), e);
      if (err == efio::ecd::LineError::Blank) continue;
      if (err != efio::ecd::LineError::None)
        throw efio::FileError(events_path, reader.lineNumber(), "malformed event line (expected 't x y p' inside the sensor)");
      if (e.t < t_from) continue;
      if (e.t >= t_to || (!to && events.size() == count)) break;
      events.push_back(e);
    }
    if (events.empty()) throw efio::DataError("efio_render: no events in the requested window");

    const efio::events::ConstantDepth depth_source({depth});
    efio::events::EventFrameRenderer renderer(cam);
    cv::Mat frame, plain;
    auto render = [&](const auto& motion) {
      if (exact) {
        renderer.renderExact(events, motion, depth_source.inverseDepth(), frame);
      } else {
        renderer.renderFast(events, motion, depth_source.inverseDepth(), frame);
      }
    };
    if (!groundtruth_path.empty()) {
      const auto trajectory = efio::io::readTrajectory(groundtruth_path);
      render(efio::events::TrajectoryMotion(trajectory, events.back().t));
    } else {
      render(efio::events::ConstantVelocityMotion(events.back().t, omega, velocity));
    }
    // The baseline: the same voting without motion.
    renderer.renderFast(events, efio::events::ConstantVelocityMotion(events.back().t, Eigen::Vector3d::Zero()),
                        depth_source.inverseDepth(), plain);
    cv::Mat image;
    efio::events::toImage8(frame, image, static_cast<float>(white), adaptive);
    efio::image::writePng(out_path, image);
    std::printf("events %zu (%.6f s to %.6f s), %s path, sharpness %.4f (without compensation %.4f, ratio %.2f)\n",
                events.size(), efio::nsToSeconds(events.front().t), efio::nsToSeconds(events.back().t),
                exact ? "exact" : "fast", efio::events::sharpness(frame), efio::events::sharpness(plain),
                efio::events::sharpness(frame) / efio::events::sharpness(plain));
  } catch (const efio::Error& e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
  return 0;
}
