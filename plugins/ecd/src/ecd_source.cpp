#include "efio/plugins/ecd/ecd_source.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "efio/io/trajectory.hpp"
#include "efio/plugins/ecd/line_parsers.hpp"
#include "efio/plugins/ecd/line_reader.hpp"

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

// One text stream: peeks the next parsed item, checks time order.
template <class Item>
class TextStream {
 public:
  using Parser = LineError (*)(std::string_view, Item&, TextStream&);

  TextStream(const fs::path& path, const char* layout, Parser parse, bool tolerate)
      : reader_(path.string()), layout_(layout), parse_(parse), tolerate_(tolerate) {}

  /// The next item, or nullptr at the end of the file.
  const Item* peek() {
    if (!has_) advance();
    return has_ ? &item_ : nullptr;
  }
  void pop() { has_ = false; }

  const LineReader& reader() const { return reader_; }
  std::size_t dropped() const { return dropped_; }
  [[noreturn]] void fail(const std::string& what) const { throw FileError(reader_.path(), reader_.lineNumber(), what); }

  // Whether equal consecutive timestamps are allowed (events: yes; IMU and frames: no).
  bool allow_equal = false;
  int width = 0, height = 0;
  std::string image_path;  // filled by the images.txt parser

 private:
  void advance() {
    std::string_view line;
    while (reader_.next(line)) {
      const LineError e = parse_(line, item_, *this);
      if (e == LineError::Blank) continue;
      if (e != LineError::None) fail(describe(e, layout_));
      if (last_ && (item_.t < *last_ || (!allow_equal && item_.t == *last_))) {
        if (tolerate_) {
          ++dropped_;
          continue;
        }
        fail("timestamp " + seconds(item_.t) + (item_.t == *last_ ? " repeats" : " goes backwards from") +
             " the previous line's " + seconds(*last_));
      }
      last_ = item_.t;
      has_ = true;
      return;
    }
  }

  LineReader reader_;
  const char* layout_;
  Parser parse_;
  bool tolerate_;
  Item item_{};
  bool has_ = false;
  std::optional<Timestamp> last_;
  std::size_t dropped_ = 0;
};

LineError eventParser(std::string_view line, Event& e, TextStream<Event>& s) {
  const LineError err = parseEventLine(line, s.width, s.height, e);
  if (err == LineError::OutOfSensor) {
    s.fail("event outside the " + std::to_string(s.width) + "x" + std::to_string(s.height) + " sensor: '" +
           std::string(line) + "'");
  }
  return err;
}

LineError imuParser(std::string_view line, ImuSample& sample, TextStream<ImuSample>&) {
  return parseImuLine(line, sample);
}

struct FrameEntry {
  Timestamp t = 0;
};

LineError imageParser(std::string_view line, FrameEntry& f, TextStream<FrameEntry>& s) {
  std::string_view image;
  const LineError err = parseImageLine(line, f.t, image);
  if (err == LineError::None) s.image_path.assign(image);
  return err;
}

}  // namespace

struct EcdSource::Streams {
  std::optional<TextStream<Event>> events;
  std::optional<TextStream<ImuSample>> imu;
  std::optional<TextStream<FrameEntry>> frames;
  fs::path folder;
  Trajectory ground_truth;
  std::size_t gt_next = 0;
  std::optional<Timestamp> batch_start;

  Frame loadFrame(int width, int height) {
    const fs::path image = folder / frames->image_path;
    cv::Mat m;
    if (fs::is_regular_file(image)) m = cv::imread(image.string(), cv::IMREAD_UNCHANGED);
    if (m.empty()) frames->fail("cannot read image '" + frames->image_path + "'");
    if (m.channels() == 3) cv::cvtColor(m, m, cv::COLOR_BGR2GRAY);
    if (m.channels() == 4) cv::cvtColor(m, m, cv::COLOR_BGRA2GRAY);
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
  info_.name = folder.string();

  auto require = [&](const char* name) {
    const fs::path p = folder / name;
    if (!fs::exists(p)) throw FileError(p.string(), std::string("missing (an ECD folder needs ") + name + ")");
    return p;
  };
  if (fs::exists(folder / "imu.txt")) {
    s.imu.emplace(folder / "imu.txt", "t ax ay az gx gy gz", imuParser, options.tolerate_disorder);
    if (!s.imu->peek()) throw FileError((folder / "imu.txt").string(), "no IMU samples (the file is empty)");
    info_.has_imu = true;
  }

  int width = options.width, height = options.height;
  if (options.read_frames && fs::exists(folder / "images.txt")) {
    s.frames.emplace(folder / "images.txt", "t images/frame_XXXXXXXX.png", imageParser, options.tolerate_disorder);
    if (s.frames->peek()) {
      info_.has_frames = true;
      if (width == 0 || height == 0) {  // the sensor size from the first image
        const fs::path image = folder / s.frames->image_path;
        cv::Mat first;
        if (fs::is_regular_file(image)) first = cv::imread(image.string(), cv::IMREAD_GRAYSCALE);
        if (first.empty()) s.frames->fail("cannot read image '" + s.frames->image_path + "'");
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
    s.events.emplace(require("events.txt"), "t x y p", eventParser, options.tolerate_disorder);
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
  if (!s.batch_start) {  // the first batch starts at the earliest timestamp of any stream
    Timestamp start = INT64_MAX;
    if (s.imu) start = s.imu->peek()->t;
    if (s.events && s.events->peek()) start = std::min(start, s.events->peek()->t);
    if (s.frames && s.frames->peek()) start = std::min(start, s.frames->peek()->t);
    if (!s.ground_truth.empty()) start = std::min(start, s.ground_truth.front().t);
    s.batch_start = start;
  }
  const Timestamp end = *s.batch_start + batch_duration_;
  Batch b;
  if (s.events) {
    while (const Event* e = s.events->peek()) {
      if (e->t >= end) break;
      b.events.push_back(*e);
      s.events->pop();
    }
  }
  if (s.imu) {
    while (const ImuSample* x = s.imu->peek()) {
      if (x->t >= end) break;
      b.imu.push_back(*x);
      s.imu->pop();
    }
  }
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
