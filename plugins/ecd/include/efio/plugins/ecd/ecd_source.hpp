#pragma once
// A Source for Event Camera Dataset folders (Mueggler et al., IJRR 2017):
//   events.txt       t x y p                      (required unless images.txt is there)
//   imu.txt          t ax ay az gx gy gz          (optional: the estimator says if it needs it)
//   images.txt       t images/frame_XXXXXXXX.png  (optional)
//   groundtruth.txt  t px py pz qx qy qz qw       (optional)
// Text is streamed through fixed buffers: memory does not grow with the file size.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "efio/core/source.hpp"

namespace efio::ecd {

struct EcdOptions {
  int width = 0;   ///< sensor size; 0: from the first image, else 240 (DAVIS240)
  int height = 0;  ///< 0: from the first image, else 180
  Duration batch_duration = milliseconds(50);
  bool read_events = true;
  bool read_frames = true;
  /// false: frames carry their timestamps only and no image (the PNGs are not decoded), for
  /// a mode whose clock is the frames but which does not look at them (events + IMU).
  bool decode_frames = true;
  /// Drop and count lines whose timestamp goes backwards instead of failing.
  bool tolerate_disorder = false;
};

class EcdSource final : public Source {
 public:
  explicit EcdSource(const std::filesystem::path& folder, EcdOptions options = {});
  ~EcdSource() override;
  EcdSource(const EcdSource&) = delete;
  EcdSource& operator=(const EcdSource&) = delete;

  const SourceInfo& info() const override { return info_; }
  std::optional<Batch> next() override;
  DropCounts dropped() const override;

  /// True if the path looks like an ECD folder (a directory with events.txt or images.txt).
  static bool looksLikeEcdFolder(const std::filesystem::path& path);

 private:
  struct Streams;
  std::unique_ptr<Streams> streams_;
  SourceInfo info_;
  Duration batch_duration_;
};

}  // namespace efio::ecd
