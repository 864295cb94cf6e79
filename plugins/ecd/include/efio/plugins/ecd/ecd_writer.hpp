#pragma once
// Writes measurements as an Event Camera Dataset folder (events.txt, imu.txt, images.txt
// with images/frame_XXXXXXXX.png, groundtruth.txt), streaming: batches are appended as
// they come. Timestamps are written as seconds with nine decimals.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "efio/core/source.hpp"

namespace efio::ecd {

class EcdWriter {
 public:
  explicit EcdWriter(const std::filesystem::path& folder);
  ~EcdWriter();
  EcdWriter(const EcdWriter&) = delete;
  EcdWriter& operator=(const EcdWriter&) = delete;

  void write(const Batch& batch);
  /// Flushes and closes every file; throws if a write failed. Called by the destructor
  /// (which swallows errors) if not called before.
  void close();

  std::size_t framesWritten() const { return frame_index_; }

 private:
  struct File;
  std::filesystem::path folder_;
  std::unique_ptr<File> events_, imu_, images_, ground_truth_;
  std::size_t frame_index_ = 0;
};

}  // namespace efio::ecd
