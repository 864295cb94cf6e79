#include "efio/plugins/ecd/ecd_source.hpp"

#include <type_traits>

#include <opencv2/imgproc.hpp>

#include "efio/io/trajectory.hpp"
#include "efio/plugins/ecd/line_parsers.hpp"
#include "efio/plugins/ecd/line_reader.hpp"
#include "efio/plugins/image/image_file.hpp"

namespace efio::ecd {
namespace fs = std::filesystem;

namespace {

std::string describe(LineError error, const char* layout) {
  switch (error) {
    case LineError::Columns: return std::string("expected '") + layout + "'";
    case LineError::NotANumber: return std::string("not a number where '") + layout + "' expects one";
    case LineError::NonFinite: return "NaN or infinite value";
    case LineError::BadPolarity: return "polarity must be 0 or 1";
    default: return "malformed line";
  }
}

std::string seconds(Timestamp t) { return io::formatSeconds(t) + " s"; }

// What a line parser may read or fill besides its item.
struct LineContext {
  int width = 0, height = 0;  // events: the sensor
  std::string image_path;     // images: filled by the parser
};

// One text stream: peeks the next parsed item, checks time order. `Parse` is a template
// argument so that the event parser inlines into the loop that fills a batch.
template <class Item, auto Parse>
class TextStream : public LineContext {
 public:
  TextStream(const fs::path& path, const char* layout, bool tolerate)
      : reader_(path.string()), layout_(layout), tolerate_(tolerate) {}

  /// The next item, or nullptr at the end of the file.
  const Item* peek() {
    if (!has_) has_ = parseNext(item_);
    return has_ ? &item_ : nullptr;
  }
  void pop() { has_ = false; }

  /// Appends every item before `end` to `out`. Each is parsed in place at the end of `out`
  /// (no copy through the peeked item), the first at or after `end` is kept for the next call.
  void takeUntil(Timestamp end, std::vector<Item>& out) {
    if (has_) {
      if (item_.t >= end) return;
      out.push_back(item_);
      has_ = false;
    }
    for (;;) {
      Item& slot = out.emplace_back();
      if constexpr (std::is_same_v<Item, Event>) {
        // The common line, parsed where it lies in the reader's buffer (no search for its
        // end first); anything else, or a time out of order, goes the way of every line.
        if (const std::size_t used = parseEventInBuffer(reader_.pending(), width, height, slot);
            used > 0 && inOrder(slot.t)) {
          reader_.skip(used);
          last_ = slot.t;
          if (slot.t < end) continue;
          item_ = slot;
          has_ = true;
          out.pop_back();
          return;
        }
      }
      if (!parseNext(slot)) {
        out.pop_back();
        return;
      }
      if (slot.t >= end) {
        item_ = slot;
        has_ = true;
        out.pop_back();
        return;
      }
    }
  }

  const LineReader& reader() const { return reader_; }
  std::size_t dropped() const { return dropped_; }
  [[noreturn]] void fail(const std::string& what) const { throw FileError(reader_.path(), reader_.lineNumber(), what); }

  // Whether equal consecutive timestamps are allowed (events: yes; IMU and frames: no).
  bool allow_equal = false;

 private:
  // Whether an item at `t` may follow the last one.
  bool inOrder(Timestamp t) const { return !last_ || t > *last_ || (allow_equal && t == *last_); }

  // Parses the next item in time order into `item`; false at the end of the file.
  bool parseNext(Item& item) {
    std::string_view line;
    while (reader_.next(line)) {
      const LineError e = Parse(line, item, static_cast<LineContext&>(*this));
      if (e == LineError::Blank) continue;
      if (e == LineError::OutOfSensor)
        fail("event outside the " + std::to_string(width) + "x" + std::to_string(height) + " sensor: '" + std::string(line) + "'");
      if (e != LineError::None) fail(describe(e, layout_));
      if (!inOrder(item.t)) {
        if (tolerate_) {
          ++dropped_;
          continue;
        }
        fail("timestamp " + seconds(item.t) + (item.t == *last_ ? " repeats" : " goes backwards from") +
             " the previous line's " + seconds(*last_));
      }
      last_ = item.t;
      return true;
    }
    return false;
  }

  LineReader reader_;
  const char* layout_;
  bool tolerate_;
  Item item_{};
  bool has_ = false;
  std::optional<Timestamp> last_;
  std::size_t dropped_ = 0;
};

LineError eventParser(std::string_view line, Event& e, LineContext& c) { return parseEventLine(line, c.width, c.height, e); }

LineError imuParser(std::string_view line, ImuSample& sample, LineContext&) { return parseImuLine(line, sample); }

struct FrameEntry {
  Timestamp t = 0;
};

LineError imageParser(std::string_view line, FrameEntry& f, LineContext& c) {
  std::string_view image;
  const LineError err = parseImageLine(line, f.t, image);
  if (err == LineError::None) c.image_path.assign(image);
  return err;
}

}  // namespace

struct EcdSource::Streams {
  std::optional<TextStream<Event, eventParser>> events;
  std::optional<TextStream<ImuSample, imuParser>> imu;
  std::optional<TextStream<FrameEntry, imageParser>> frames;
  std::size_t last_batch_events = 0;  // to reserve the next batch
  fs::path folder;
  bool decode_frames = true;  // false: the frames' timestamps only
  Trajectory ground_truth;
  std::size_t gt_next = 0;
  std::optional<Timestamp> batch_start;

  // The image of the images.txt line last read; an error names that line.
  cv::Mat readImage(const fs::path& file) const {
    try {
      return image::read(file);
    } catch (const image::ImageFileError& e) {
      const std::string what = "cannot read image '" + frames->image_path + "'";
      if (!fs::is_regular_file(file)) frames->fail(what);  // missing: nothing more to say
      frames->fail(what + ": " + e.reason());
    }
  }

  Frame loadFrame(int width, int height) {
    if (!decode_frames) return Frame{frames->peek()->t, {}, {}};
    const fs::path image = folder / frames->image_path;
    cv::Mat m = readImage(image);
    if (m.channels() == 3) cv::cvtColor(m, m, cv::COLOR_BGR2GRAY);
    if (m.depth() == CV_16U) m.convertTo(m, CV_8U, 1.0 / 257.0);
    if (m.type() != CV_8UC1) frames->fail("image '" + frames->image_path + "' is not an 8-bit grey or colour image");
    if (m.cols != width || m.rows != height)
      frames->fail("image '" + frames->image_path + "' is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                   ", expected " + std::to_string(width) + "x" + std::to_string(height));
    Frame f;
    f.t = frames->peek()->t;
    f.image = m;
    return f;
  }
};

bool EcdSource::looksLikeEcdFolder(const fs::path& path) {
  return fs::is_directory(path) && (fs::exists(path / "events.txt") || fs::exists(path / "images.txt"));
}

EcdSource::EcdSource(const fs::path& folder, EcdOptions options)
    : streams_(std::make_unique<Streams>()), batch_duration_(options.batch_duration) {
  if (!fs::is_directory(folder)) throw FileError(folder.string(), "not a directory (expected an ECD sequence folder)");
  if (batch_duration_ <= 0) throw ConfigError("EcdSource: batch_duration must be positive");
  auto& s = *streams_;
  s.folder = folder;
  s.decode_frames = options.decode_frames;
  info_.name = folder.string();

  auto require = [&](const char* name) {
    const fs::path p = folder / name;
    if (!fs::exists(p)) throw FileError(p.string(), std::string("missing (an ECD folder needs ") + name + ")");
    return p;
  };
  if (fs::exists(folder / "imu.txt")) {
    s.imu.emplace(folder / "imu.txt", "t ax ay az gx gy gz", options.tolerate_disorder);
    if (!s.imu->peek()) throw FileError((folder / "imu.txt").string(), "no IMU samples (the file is empty)");
    info_.has_imu = true;
  }

  int width = options.width, height = options.height;
  if (options.read_frames && fs::exists(folder / "images.txt")) {
    s.frames.emplace(folder / "images.txt", "t images/frame_XXXXXXXX.png", options.tolerate_disorder);
    if (s.frames->peek()) {
      info_.has_frames = true;
      if (width == 0 || height == 0) {  // the sensor size from the first image
        const cv::Mat first = s.readImage(folder / s.frames->image_path);
        width = first.cols;
        height = first.rows;
      }
    }
  }
  if (width == 0 || height == 0) {
    width = 240;
    height = 180;
  }
  info_.width = width;
  info_.height = height;

  if (options.read_events && (fs::exists(folder / "events.txt") || !info_.has_frames)) {
    s.events.emplace(require("events.txt"), "t x y p", options.tolerate_disorder);
    s.events->allow_equal = true;
    s.events->width = width;
    s.events->height = height;
    if (!s.events->peek()) throw FileError((folder / "events.txt").string(), "no events (the file is empty)");
    info_.has_events = true;
  }
  if (fs::exists(folder / "groundtruth.txt")) {
    s.ground_truth = io::readTrajectory((folder / "groundtruth.txt").string());
    info_.has_ground_truth = !s.ground_truth.empty();
  }
}

EcdSource::~EcdSource() = default;

std::optional<Batch> EcdSource::next() {
  auto& s = *streams_;
  // The earliest timestamp still to come in any stream.
  Timestamp next_t = INT64_MAX;
  if (s.imu && s.imu->peek()) next_t = std::min(next_t, s.imu->peek()->t);
  if (s.events && s.events->peek()) next_t = std::min(next_t, s.events->peek()->t);
  if (s.frames && s.frames->peek()) next_t = std::min(next_t, s.frames->peek()->t);
  if (s.gt_next < s.ground_truth.size()) next_t = std::min(next_t, s.ground_truth[s.gt_next].t);
  if (!s.batch_start) s.batch_start = next_t;  // the first batch starts there
  // Nothing for two batches or more (a gap, or a timestamp far off): skip to the next item.
  if (next_t != INT64_MAX && next_t > *s.batch_start && next_t - *s.batch_start >= 2 * batch_duration_)
    *s.batch_start += (next_t - *s.batch_start) / batch_duration_ * batch_duration_;
  const Timestamp end = *s.batch_start + batch_duration_;
  Batch b;
  if (s.events) {
    b.events.reserve(s.last_batch_events + s.last_batch_events / 4 + 16);
    s.events->takeUntil(end, b.events);
    s.last_batch_events = b.events.size();
  }
  if (s.imu) s.imu->takeUntil(end, b.imu);
  if (s.frames) {
    while (const FrameEntry* f = s.frames->peek()) {
      if (f->t >= end) break;
      b.frames.push_back(s.loadFrame(info_.width, info_.height));
      s.frames->pop();
    }
  }
  while (s.gt_next < s.ground_truth.size() && s.ground_truth[s.gt_next].t < end)
    b.ground_truth.push_back(s.ground_truth[s.gt_next++]);
  s.batch_start = end;

  const bool exhausted = (!s.events || !s.events->peek()) && (!s.imu || !s.imu->peek()) && (!s.frames || !s.frames->peek()) &&
                         s.gt_next == s.ground_truth.size();
  if (b.empty() && exhausted) return std::nullopt;
  return b;
}

DropCounts EcdSource::dropped() const {
  DropCounts d;
  const auto& s = *streams_;
  if (s.events) d.events = s.events->dropped();
  if (s.imu) d.imu = s.imu->dropped();
  if (s.frames) d.frames = s.frames->dropped();
  return d;
}

}  // namespace efio::ecd
