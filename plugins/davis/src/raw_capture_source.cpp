#include "efio/plugins/davis/raw_capture_source.hpp"

#include <algorithm>

#include "efio/core/error.hpp"

namespace efio::davis {

RawCaptureSource::RawCaptureSource(const std::filesystem::path& path, const RawCaptureOptions& options)
    : options_(options), in_(path, std::ios::binary), decoder_(options.decoder), chunk_(std::max<std::size_t>(1, options.chunk_bytes)) {
  if (!in_) throw FileError(path.string(), "cannot open");
  if (options.batch_duration <= 0) throw ConfigError("batch_duration must be positive");
  info_.name = path.string();
  info_.width = decoder_.width();
  info_.height = decoder_.height();
  info_.has_events = info_.has_imu = info_.has_frames = true;  // a DAVIS streams all three
}

std::optional<Batch> RawCaptureSource::next() {
  const auto full = [&] {
    const auto s = timeSpan(pending_);
    return s && s->length() >= options_.batch_duration;
  };
  while (in_ && !full()) {
    in_.read(reinterpret_cast<char*>(chunk_.data()), static_cast<std::streamsize>(chunk_.size()));
    const auto n = static_cast<std::size_t>(in_.gcount());
    if (n == 0) break;
    decoder_.feed(std::span(chunk_.data(), n), pending_, &triggers_);
  }
  if (in_.bad()) throw FileError(info_.name, "read error at byte " + std::to_string(decoder_.counts().bytes));
  if (pending_.empty()) return std::nullopt;
  Batch out = std::move(pending_);
  pending_ = Batch{};
  return out;
}

}  // namespace efio::davis
