// The AEDAT source: one reader per version (reader.hpp), packets batched by file time.
#include "efio/plugins/aedat/aedat_source.hpp"

#include <algorithm>
#include <fstream>
#include <utility>

#include "reader.hpp"

namespace efio::aedat {

struct AedatSource::Impl {
  std::unique_ptr<detail::Reader> reader;
  AedatOptions options;
  Batch pending;  // read, not yet handed out
  bool done = false;
  Timestamp last_event = std::numeric_limits<Timestamp>::min();
  Timestamp last_imu = std::numeric_limits<Timestamp>::min();
  Timestamp last_frame = std::numeric_limits<Timestamp>::min();
};

std::optional<Version> AedatSource::detect(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string magic(12, '\0');
  in.read(magic.data(), 12);
  if (in.gcount() != 12) return std::nullopt;
  if (magic == "#!AER-DAT2.0") return Version::Aedat2;
  if (magic == "#!AER-DAT3.1") return Version::Aedat31;
  if (magic == "#!AER-DAT4.0") return Version::Aedat4;
  return std::nullopt;
}

AedatSource::AedatSource(const std::filesystem::path& path, AedatOptions options) : impl_(std::make_unique<Impl>()) {
  if (!std::filesystem::exists(path)) throw FileError(path.string(), "no such file");
  const auto v = detect(path);
  if (!v) throw FileError(path.string(), "not an AEDAT file (the first line is none of #!AER-DAT2.0, 3.1 or 4.0)");
  version_ = *v;
  impl_->options = options;
  impl_->reader = version_ == Version::Aedat2    ? detail::openAedat2(path, options)
                  : version_ == Version::Aedat31 ? detail::openAedat31(path, options)
                                                 : detail::openAedat4(path, options);
  info_ = impl_->reader->info;
  info_.has_events = info_.has_events && options.read_events;
  info_.has_frames = info_.has_frames && options.read_frames;
}

AedatSource::~AedatSource() = default;

const AedatCounts& AedatSource::counts() const { return impl_->reader->counts; }

namespace {

// Keeps the items of one stream that go forward in time; a step back is an error naming
// the file, or (tolerant) dropped and counted.
template <class T>
void keepOrdered(std::vector<T>& items, Timestamp& last, bool tolerate, std::size_t& dropped, const std::string& file,
                 const char* stream, bool strictly) {
  std::size_t kept = 0;
  for (auto& x : items) {
    const bool back = strictly ? x.t <= last : x.t < last;
    if (back) {
      if (!tolerate)
        throw DataError(file + ": " + stream + " timestamp " + std::to_string(x.t) + " ns goes back in time (previous " +
                        std::to_string(last) + " ns)");
      ++dropped;
      continue;
    }
    last = x.t;
    items[kept++] = std::move(x);
  }
  items.resize(kept);
}

}  // namespace

std::optional<Batch> AedatSource::next() {
  Impl& m = *impl_;
  Batch& p = m.pending;
  // Read packets until the pending items span a batch (or the file ends).
  Batch packet;
  while (!m.done && (p.empty() || timeSpan(p)->length() < m.options.batch_duration)) {
    packet = {};
    if (!m.reader->next(packet)) {
      m.done = true;
      break;
    }
    const bool tolerate = m.options.tolerate_disorder;
    keepOrdered(packet.events, m.last_event, tolerate, dropped_.events, info_.name, "event", false);
    keepOrdered(packet.imu, m.last_imu, tolerate, dropped_.imu, info_.name, "IMU", true);
    keepOrdered(packet.frames, m.last_frame, tolerate, dropped_.frames, info_.name, "frame", true);
    p.events.insert(p.events.end(), packet.events.begin(), packet.events.end());
    p.imu.insert(p.imu.end(), packet.imu.begin(), packet.imu.end());
    for (auto& f : packet.frames) p.frames.push_back(std::move(f));
  }
  if (p.empty()) return std::nullopt;
  return std::exchange(p, Batch{});
}

}  // namespace efio::aedat
