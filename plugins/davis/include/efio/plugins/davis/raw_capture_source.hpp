#pragma once
// A Source over a raw DAVIS capture: the concatenated bulk-IN payloads of a session, as
// `efio_record --davis --raw-out FILE` writes them. Decoded in bounded chunks.
#include <filesystem>
#include <fstream>
#include <vector>

#include "efio/core/source.hpp"
#include "efio/plugins/davis/decoder.hpp"

namespace efio::davis {

struct RawCaptureOptions {
  DecoderOptions decoder;
  Duration batch_duration = milliseconds(50);  ///< of device time
  std::size_t chunk_bytes = 8192;             ///< read (and decoded) at a time, like one USB transfer
};

class RawCaptureSource final : public Source {
 public:
  explicit RawCaptureSource(const std::filesystem::path& path, const RawCaptureOptions& options = {});
  const SourceInfo& info() const override { return info_; }
  std::optional<Batch> next() override;
  /// Everything the decoder dropped is counted here (a raw stream has no tolerant mode).
  const DecoderCounts& counts() const { return decoder_.counts(); }
  const std::vector<Trigger>& triggers() const { return triggers_; }

 private:
  RawCaptureOptions options_;
  SourceInfo info_;
  std::ifstream in_;
  DavisDecoder decoder_;
  std::vector<std::uint8_t> chunk_;
  std::vector<Trigger> triggers_;
  Batch pending_;
};

}  // namespace efio::davis
