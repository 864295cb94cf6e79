// AEDAT 4.0 (iniVation DV): "#!AER-DAT4.0\r\n", a size-prefixed FlatBuffer IOHeader
// (compression, data table position, an XML description of the streams), then packets
// {int32 stream id, int32 size, compressed size-prefixed FlatBuffer} up to the data table.
#include <lz4frame.h>
#include <zstd.h>

#include <map>

#include <opencv2/imgproc.hpp>

#include "efio/aedat/fb/events_generated.h"
#include "efio/aedat/fb/frame_generated.h"
#include "efio/aedat/fb/imu_generated.h"
#include "efio/aedat/fb/io_header_generated.h"
#include "efio/aedat/fb/trigger_generated.h"
#include "reader.hpp"

namespace efio::aedat::detail {
namespace {

constexpr std::size_t kMaxPacketBytes = std::size_t{256} << 20;  // decompressed; far above DV's packets

struct Stream {
  std::string type;  // EVTS, FRME, IMUS, TRIG, ...
  int width = 0, height = 0;
};

// The text of the attribute `key` in `body` (<attr key="KEY" type="...">TEXT</attr>).
std::string attribute(const std::string& body, const std::string& key) {
  const auto at = body.find("key=\"" + key + "\"");
  if (at == std::string::npos) return {};
  const auto open = body.find('>', at), close = body.find('<', at);
  if (open == std::string::npos || close == std::string::npos || close < open) return {};
  return body.substr(open + 1, close - open - 1);
}

// A non-negative decimal number of at most 9 digits, else -1.
int number(const std::string& s) {
  if (s.empty() || s.size() > 9) return -1;
  int v = 0;
  for (const char c : s) {
    if (c < '0' || c > '9') return -1;
    v = 10 * v + (c - '0');
  }
  return v;
}

// The streams of the XML description: <node name="ID" path=".../outInfo/ID/"> with a
// typeIdentifier attribute and, for cameras, sizeX and sizeY in its info node.
std::map<std::int32_t, Stream> parseStreams(const std::string& xml) {
  std::vector<std::pair<std::int32_t, std::size_t>> starts;
  const std::string tag = "<node name=\"";
  for (auto at = xml.find(tag); at != std::string::npos; at = xml.find(tag, at + 1)) {
    const auto name_end = xml.find('"', at + tag.size());
    if (name_end == std::string::npos) break;
    const std::string name = xml.substr(at + tag.size(), name_end - at - tag.size());
    const auto line_end = xml.find('>', name_end);
    const std::string rest = xml.substr(name_end, line_end == std::string::npos ? std::string::npos : line_end - name_end);
    if (number(name) >= 0 && rest.find("outInfo/" + name + "/") != std::string::npos) starts.emplace_back(number(name), at);
  }
  std::map<std::int32_t, Stream> streams;
  for (std::size_t k = 0; k < starts.size(); ++k) {
    const std::size_t end = k + 1 < starts.size() ? starts[k + 1].second : xml.size();
    const std::string body = xml.substr(starts[k].second, end - starts[k].second);
    streams[starts[k].first] = {attribute(body, "typeIdentifier"), std::max(0, number(attribute(body, "sizeX"))),
                                std::max(0, number(attribute(body, "sizeY")))};
  }
  return streams;
}

class Aedat4Reader final : public Reader {
 public:
  Aedat4Reader(const std::filesystem::path& path, const AedatOptions& o) : file_(path), options_(o) {
    char magic[14];
    file_.read(magic, sizeof magic, "the version line");
    if (std::string(magic, sizeof magic) != "#!AER-DAT4.0\r\n") file_.fail(0, "not an AEDAT 4.0 file");
    std::uint8_t prefix[4];
    file_.read(prefix, 4, "the IOHeader size");
    const auto length = littleEndian<std::uint32_t>(prefix);
    if (length > file_.remaining()) file_.fail(14, "IOHeader of " + std::to_string(length) + " bytes beyond the end of the file");
    std::vector<std::uint8_t> header(4 + length);
    std::memcpy(header.data(), prefix, 4);
    file_.read(header.data() + 4, length, "the IOHeader");
    flatbuffers::Verifier verifier(header.data(), header.size());
    if (!fb::VerifySizePrefixedIOHeaderBuffer(verifier)) file_.fail(14, "corrupt IOHeader (not an IOHE FlatBuffer)");
    const fb::IOHeader* h = fb::GetSizePrefixedIOHeader(header.data());
    compression_ = static_cast<int>(h->compression());
    if (compression_ < 0 || compression_ > 4)
      file_.fail(14, "unknown compression id " + std::to_string(compression_) +
                         " (0 none, 1 LZ4, 2 LZ4 high, 3 Zstd, 4 Zstd high)");
    end_ = h->data_table_position() > 0 ? static_cast<std::uint64_t>(h->data_table_position()) : file_.size();
    if (end_ > file_.size()) end_ = file_.size();  // a file cut short: read what is there
    streams_ = parseStreams(h->info_node() ? h->info_node()->str() : std::string());
    if (streams_.empty()) file_.fail(14, "the IOHeader describes no stream");
    info.name = file_.name();
    for (const auto& [id, s] : streams_) {
      if (s.type == "EVTS") info.has_events = true;
      if (s.type == "FRME") info.has_frames = true;
      if (s.type == "IMUS") info.has_imu = true;
      if ((s.type == "EVTS" || s.type == "FRME") && s.width > 0 && info.width == 0) {
        info.width = s.width;
        info.height = s.height;
      }
    }
    if (o.width > 0) {
      info.width = o.width;
      info.height = o.height;
    }
  }

  bool next(Batch& out) override {
    if (file_.offset() >= end_) return false;
    const std::uint64_t at = file_.offset();
    std::uint8_t head[8];
    file_.read(head, 8, "a packet header");
    const auto id = littleEndian<std::int32_t>(head);
    const auto size = littleEndian<std::int32_t>(head + 4);
    const auto stream = streams_.find(id);
    if (stream == streams_.end()) {
      std::string ids;
      for (const auto& s : streams_) ids += (ids.empty() ? "" : ", ") + std::to_string(s.first);
      file_.fail(at, "packet of stream id " + std::to_string(id) + ", which is not in the header's stream table (ids " +
                         ids + ")");
    }
    if (size <= 0 || static_cast<std::uint64_t>(size) > end_ - file_.offset())
      file_.fail(at, "packet of stream " + std::to_string(id) + " declares " + std::to_string(size) + " bytes, " +
                         std::to_string(end_ - file_.offset()) + " left (truncated file?)");
    const auto raw = file_.bytes(static_cast<std::size_t>(size), "a packet");
    ++counts.packets;
    const std::vector<std::uint8_t> data = decompress(raw, at, id);
    decode(stream->second, data, at, id, out);
    return true;
  }

 private:
  std::vector<std::uint8_t> decompress(const std::vector<std::uint8_t>& in, std::uint64_t at, std::int32_t id) const {
    const std::string where = "packet of stream " + std::to_string(id);
    if (compression_ == 0) return in;
    std::vector<std::uint8_t> out;
    if (compression_ <= 2) {
      LZ4F_dctx* ctx = nullptr;
      if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) file_.fail(at, "cannot start LZ4");
      std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> guard(ctx, LZ4F_freeDecompressionContext);
      std::size_t pos = 0, hint = 1;
      out.resize(std::max<std::size_t>(in.size() * 4, 4096));
      std::size_t produced = 0;
      while (pos < in.size() && hint != 0) {
        if (produced == out.size()) {
          if (out.size() >= kMaxPacketBytes) file_.fail(at, where + ": decompresses to more than 256 MiB");
          out.resize(out.size() * 2);
        }
        std::size_t dst = out.size() - produced, src = in.size() - pos;
        hint = LZ4F_decompress(ctx, out.data() + produced, &dst, in.data() + pos, &src, nullptr);
        if (LZ4F_isError(hint)) file_.fail(at, where + ": corrupt LZ4 data (" + LZ4F_getErrorName(hint) + ")");
        produced += dst;
        pos += src;
        if (dst == 0 && src == 0) break;
      }
      if (hint != 0) file_.fail(at, where + ": LZ4 frame ends early (corrupt or truncated packet)");
      out.resize(produced);
      return out;
    }
    std::unique_ptr<ZSTD_DStream, decltype(&ZSTD_freeDStream)> ctx(ZSTD_createDStream(), ZSTD_freeDStream);
    ZSTD_inBuffer src{in.data(), in.size(), 0};
    std::size_t ret = 1;
    out.resize(std::max<std::size_t>(in.size() * 4, 4096));
    std::size_t produced = 0;
    while (ret != 0) {
      if (produced == out.size()) {
        if (out.size() >= kMaxPacketBytes) file_.fail(at, where + ": decompresses to more than 256 MiB");
        out.resize(out.size() * 2);
      }
      ZSTD_outBuffer dst{out.data() + produced, out.size() - produced, 0};
      ret = ZSTD_decompressStream(ctx.get(), &dst, &src);
      if (ZSTD_isError(ret)) file_.fail(at, where + ": corrupt Zstd data (" + ZSTD_getErrorName(ret) + ")");
      produced += dst.pos;
      if (src.pos == src.size && dst.pos < dst.size && ret != 0) file_.fail(at, where + ": Zstd frame ends early");
    }
    out.resize(produced);
    return out;
  }

  template <class T>
  const T* root(const std::vector<std::uint8_t>& data, bool (*verify)(flatbuffers::Verifier&), std::uint64_t at,
                const Stream& s, std::int32_t id) const {
    flatbuffers::Verifier verifier(data.data(), data.size());
    if (!verify(verifier))
      file_.fail(at, "packet of stream " + std::to_string(id) + " is not a valid " + s.type + " FlatBuffer");
    return flatbuffers::GetSizePrefixedRoot<T>(data.data());
  }

  void decode(const Stream& s, const std::vector<std::uint8_t>& data, std::uint64_t at, std::int32_t id, Batch& out) {
    const auto bad = [&](const std::string& what) { file_.fail(at, "packet of stream " + std::to_string(id) + ": " + what); };
    if (s.type == "EVTS") {
      if (!options_.read_events) return;
      const auto* p = root<fb::EventPacket>(data, fb::VerifySizePrefixedEventPacketBuffer, at, s, id);
      if (!p->elements()) return;
      for (const fb::Event* e : *p->elements()) {
        if (e->x() < 0 || e->y() < 0 || (info.width > 0 && (e->x() >= info.width || e->y() >= info.height)))
          bad("event at (" + std::to_string(e->x()) + ", " + std::to_string(e->y()) + ") outside the " +
              std::to_string(info.width) + "x" + std::to_string(info.height) + " sensor");
        out.events.push_back({file_.nanoseconds(e->timestamp(), at), static_cast<std::uint16_t>(e->x()),
                              static_cast<std::uint16_t>(e->y()), e->polarity()});
      }
    } else if (s.type == "IMUS") {
      const auto* p = root<fb::ImuPacket>(data, fb::VerifySizePrefixedImuPacketBuffer, at, s, id);
      if (!p->elements()) return;
      for (const fb::Imu* m : *p->elements()) {
        ImuSample x;
        x.t = file_.nanoseconds(m->timestamp(), at);
        x.acc = kGravity * Eigen::Vector3d(m->accelerometer_x(), m->accelerometer_y(), m->accelerometer_z());
        x.gyro = kDegToRad * Eigen::Vector3d(m->gyroscope_x(), m->gyroscope_y(), m->gyroscope_z());
        if (!x.acc.allFinite() || !x.gyro.allFinite()) bad("IMU sample that is not finite");
        out.imu.push_back(x);
      }
    } else if (s.type == "FRME") {
      if (!options_.read_frames) return;
      const auto* f = root<fb::Frame>(data, fb::VerifySizePrefixedFrameBuffer, at, s, id);
      const int channels = f->format() == fb::FrameFormat::GRAY ? 1 : f->format() == fb::FrameFormat::BGR ? 3
                           : f->format() == fb::FrameFormat::BGRA ? 4 : 0;
      if (channels == 0) bad("frame format " + std::to_string(static_cast<int>(f->format())) + " (expected gray, BGR or BGRA)");
      const std::size_t n = static_cast<std::size_t>(std::max(0, int{f->size_x()})) * static_cast<std::size_t>(std::max(0, int{f->size_y()}));
      if (n == 0 || !f->pixels() || f->pixels()->size() != n * static_cast<std::size_t>(channels))
        bad("frame of " + std::to_string(f->size_x()) + "x" + std::to_string(f->size_y()) + " with " +
            std::to_string(f->pixels() ? f->pixels()->size() : 0) + " pixel bytes");
      const cv::Mat view(f->size_y(), f->size_x(), CV_8UC(channels), const_cast<std::uint8_t*>(f->pixels()->data()));
      Frame frame;
      frame.t = file_.nanoseconds(f->timestamp(), at);
      if (channels == 1) frame.image = view.clone();
      else cv::cvtColor(view, frame.image, channels == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
      // Older DV files leave the exposure field out: the exposure's start and end tell it.
      if (f->exposure() > 0)
        frame.exposure = file_.nanoseconds(f->exposure(), at);
      else if (f->timestamp_end_of_exposure() > f->timestamp_start_of_exposure() && f->timestamp_start_of_exposure() > 0)
        frame.exposure = file_.nanoseconds(f->timestamp_end_of_exposure() - f->timestamp_start_of_exposure(), at);
      out.frames.push_back(std::move(frame));
    } else if (s.type == "TRIG") {
      const auto* p = root<fb::TriggerPacket>(data, fb::VerifySizePrefixedTriggerPacketBuffer, at, s, id);
      if (p->elements()) counts.triggers += p->elements()->size();
    } else {
      ++counts.skipped_packets;
    }
  }

  mutable File file_;
  AedatOptions options_;
  int compression_ = 0;
  std::uint64_t end_ = 0;
  std::map<std::int32_t, Stream> streams_;
};

}  // namespace

std::unique_ptr<Reader> openAedat4(const std::filesystem::path& path, const AedatOptions& o) {
  return std::make_unique<Aedat4Reader>(path, o);
}

}  // namespace efio::aedat::detail
