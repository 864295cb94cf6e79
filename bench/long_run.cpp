// efio_long_run: memory over a long run. A simulated sequence (default 20 s of the poster,
// hovering) replayed back to back with its time shifted, until `--minutes` of data have
// gone through the events + frames + IMU estimator; prints the resident set size at every
// minute of data, the most landmarks the window held and the restarts. At each seam the
// camera jumps back to where it started: by millimetres when hovering, by metres with
// `--motion 6dof` (a kidnapped camera: it is judged lost and re-initialised in a new
// gauge; the end reports how long after each seam the new gauge began).
//   efio_long_run [--minutes M] [--length S] [--motion hover|6dof|translation]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <vector>
#include <string>

#include "efio/core/memory_source.hpp"
#include "efio/estimator/run.hpp"
#include "efio/plugins/sim/simulator.hpp"

#include "../examples/common/process.hpp"

using namespace efio;

namespace {

struct Rss {
  long current_kb = 0, peak_kb = 0;
};
Rss rss() {
  std::ifstream in("/proc/self/status");
  Rss r;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) r.current_kb = std::stol(line.substr(6));
    if (line.rfind("VmHWM:", 0) == 0) r.peak_kb = std::stol(line.substr(6));
  }
  return r;
}

// Replays one recorded sequence `loops` times, each copy shifted by the sequence's span.
class LoopSource final : public Source {
 public:
  LoopSource(SourceInfo info, const Batch& all, int loops) : info_(std::move(info)), all_(all), loops_(loops) {
    first_ = all.imu.front().t;
    span_ = all.imu.back().t - first_ + milliseconds(1);
    info_.has_ground_truth = false;
  }
  const SourceInfo& info() const override { return info_; }
  std::optional<Batch> next() override {
    if (loop_ == loops_) return std::nullopt;
    const Timestamp from = first_ + cursor_, to = from + milliseconds(50);
    const Duration shift = loop_ * span_;
    Batch b;
    for (; e_ < all_.events.size() && all_.events[e_].t < to; ++e_) {
      Event x = all_.events[e_];
      if (x.t < first_) continue;  // each copy starts with the IMU: streams stay in order at the seams
      x.t += shift;
      b.events.push_back(x);
    }
    for (; i_ < all_.imu.size() && all_.imu[i_].t < to; ++i_) {
      ImuSample x = all_.imu[i_];
      x.t += shift;
      b.imu.push_back(x);
    }
    for (; f_ < all_.frames.size() && all_.frames[f_].t < to; ++f_) {
      Frame x = all_.frames[f_];
      if (x.t < first_) continue;
      x.t += shift;
      b.frames.push_back(x);
    }
    cursor_ += milliseconds(50);
    if (cursor_ >= span_) {  // the next copy
      ++loop_;
      cursor_ = 0;
      e_ = i_ = f_ = 0;
    }
    return b;
  }

 private:
  SourceInfo info_;
  const Batch& all_;
  int loops_, loop_ = 0;
  Timestamp first_ = 0;
  Duration span_ = 0, cursor_ = 0;
  std::size_t e_ = 0, i_ = 0, f_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  efio::examples::setUpProcess();
  double minutes = 10, length = 20;
  std::string motion = "hover";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--minutes") minutes = std::stod(argv[i + 1]);
    else if (a == "--length") length = std::stod(argv[i + 1]);
    else if (a == "--motion") motion = argv[i + 1];
    else {
      std::fprintf(stderr, "usage: efio_long_run [--minutes M] [--length S] [--motion hover|6dof|translation]\n");
      return 1;
    }
  }
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // a line at a time, also into a file
  sim::SimParams p;
  p.trajectory.duration = length;
  p.trajectory.kind = sim::motionFromString(motion);
  sim::SimSource sim(p);
  const SourceInfo info = sim.info();
  const Batch all = readAll(sim);
  const Rss loaded = rss();
  std::printf("sequence: %.0f s of %s, %zu events, %zu frames; RSS after simulating it %.0f MiB\n", length, motion.c_str(), all.events.size(),
              all.frames.size(), loaded.current_kb / 1024.0);
  const int loops = static_cast<int>(std::ceil(minutes * 60 / length));
  LoopSource source(info, all, loops);
  estimator::Params<estimator::EventsFramesImu> params;
  estimator::RunOptions o;
  o.keep_outputs = false;  // the estimator's own memory, not a growing trajectory
  std::optional<Timestamp> start;
  int next_minute = 1;
  std::size_t outputs = 0, max_landmarks = 0, reinit = 0;
  std::vector<Timestamp> new_gauges;
  std::printf("%8s %10s %10s %14s %12s %8s\n", "minute", "RSS [MiB]", "peak [MiB]", "above start", "landmarks", "restarts");
  o.on_output = [&](const estimator::Output& x) {
    if (!start) start = x.t;
    ++outputs;
    max_landmarks = std::max(max_landmarks, x.landmarks_in_window);
    reinit += x.status == estimator::TrackingStatus::Reinitialized;
    if (x.gauge > new_gauges.size()) new_gauges.push_back(x.t);
    if (nsToSeconds(x.t - *start) >= 60.0 * next_minute) {
      const Rss r = rss();
      std::printf("%8d %10.1f %10.1f %13.1f%% %12zu %8zu\n", next_minute, r.current_kb / 1024.0, r.peak_kb / 1024.0,
                  100.0 * (r.current_kb - loaded.current_kb) / loaded.current_kb, max_landmarks, reinit);
      std::fflush(stdout);
      ++next_minute;
    }
  };
  const auto result = estimator::run<estimator::EventsFramesImu>(source, p.rig, params, o);
  std::printf("%zu outputs over %.1f min of data in %.1f s (%.1fx real time), %zu restarts\n", outputs,
              result.data_seconds / 60, result.wall_seconds, result.data_seconds / result.wall_seconds, result.stats.reinitializations);
  // Each seam (a kidnap with --motion 6dof): the first new gauge after it, before the next.
  const Duration span = all.imu.back().t - all.imu.front().t + milliseconds(1);
  std::vector<double> delays;
  std::size_t seams = 0;
  for (int k = 1; k < loops; ++k) {
    const Timestamp seam = all.imu.front().t + k * span;
    ++seams;
    for (const Timestamp g : new_gauges)
      if (g >= seam && g < seam + span) {
        delays.push_back(nsToSeconds(g - seam));
        break;
      }
  }
  std::sort(delays.begin(), delays.end());
  std::printf("%zu seams: %zu followed by a new gauge (%zu new gauges in all)", seams, delays.size(), new_gauges.size());
  if (!delays.empty())
    std::printf(", %.2f s after the seam at the median, %.2f s at most", delays[delays.size() / 2], delays.back());
  std::printf("\n");
  return 0;
}
