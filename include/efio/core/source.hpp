#pragma once
// The source interface: every plugin (dataset folders, bags, cameras, the simulator) yields
// measurements as a sequence of batches. Runtime dispatch happens once per batch, never per
// event.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "efio/core/event.hpp"
#include "efio/core/frame.hpp"
#include "efio/core/imu_sample.hpp"
#include "efio/core/stamped_pose.hpp"

namespace efio {

/// A slice of every stream. Within one stream, timestamps increase across batches (events:
/// never decrease). Sources advance all streams together, so a batch covers about the same
/// time span in each.
struct Batch {
  EventArray events;
  std::vector<ImuSample> imu;
  std::vector<Frame> frames;
  Trajectory ground_truth;  ///< T_W_C of the camera, when the source has it

  bool empty() const { return events.empty() && imu.empty() && frames.empty() && ground_truth.empty(); }
};

/// From the oldest to the newest measurement of a batch, over events, IMU and frames.
struct TimeSpan {
  Timestamp first = 0, last = 0;
  Duration length() const { return last - first; }
};
/// The batch's time span; nullopt when it has no events, IMU samples or frames.
inline std::optional<TimeSpan> timeSpan(const Batch& b) {
  std::optional<TimeSpan> s;
  const auto cover = [&](const auto& items) {
    if (items.empty()) return;
    const Timestamp a = items.front().t, z = items.back().t;
    s = s ? TimeSpan{a < s->first ? a : s->first, z > s->last ? z : s->last} : TimeSpan{a, z};
  };
  cover(b.events);
  cover(b.imu);
  cover(b.frames);
  return s;
}

/// What a source holds, known before the first batch.
struct SourceInfo {
  std::string name;         ///< e.g. the folder or file it reads
  int width = 0;            ///< sensor size in pixels (0 when unknown)
  int height = 0;
  bool has_events = false;
  bool has_imu = false;
  bool has_frames = false;
  bool has_ground_truth = false;
};

/// Counts of measurements a source dropped (only in tolerant mode) per stream, and the IMU
/// samples rejected as non-finite or absurd (always: they must never be integrated).
struct DropCounts {
  std::size_t events = 0, imu = 0, frames = 0, ground_truth = 0;
  std::size_t invalid_imu = 0;
  std::size_t total() const { return events + imu + frames + ground_truth + invalid_imu; }
};

class Source {
 public:
  virtual ~Source() = default;
  virtual const SourceInfo& info() const = 0;
  /// The next batch, or nullopt at the end of the data. Throws an efio::Error (naming the
  /// file and line, or topic and message) on invalid data.
  virtual std::optional<Batch> next() = 0;
  /// Measurements dropped so far (tolerant mode only; zero otherwise).
  virtual DropCounts dropped() const { return {}; }
};

}  // namespace efio
