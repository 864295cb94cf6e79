#include "efio/plugins/ecd/ecd_writer.hpp"

#include <charconv>
#include <cstring>


#include "efio/core/error.hpp"
#include "efio/io/parse.hpp"
#include "efio/plugins/image/image_file.hpp"

namespace efio::ecd {
namespace fs = std::filesystem;

// A buffered output file with cheap number formatting.
struct EcdWriter::File {
  explicit File(const fs::path& p) : path(p.string()), f(std::fopen(path.c_str(), "wb")) {
    if (!f) throw FileError(path, "cannot write file");
    std::setvbuf(f, nullptr, _IOFBF, 1 << 20);
  }
  ~File() {
    if (f) std::fclose(f);
  }
  void put(const char* s, std::size_t n) {
    if (std::fwrite(s, 1, n, f) != n) throw FileError(path, "write failed");
  }
  void close() {
    if (f && std::fclose(f) != 0) {
      f = nullptr;
      throw FileError(path, "write failed");
    }
    f = nullptr;
  }
  std::string path;
  std::FILE* f;
};

namespace {

// Seconds with nine decimals, without allocation.
char* putSeconds(char* p, Timestamp t) {
  if (t < 0) {
    *p++ = '-';
    t = -t;
  }
  p = std::to_chars(p, p + 20, t / kNanosecondsPerSecond).ptr;
  *p++ = '.';
  std::int64_t frac = t % kNanosecondsPerSecond;
  for (int i = 8; i >= 0; --i) {
    p[i] = static_cast<char>('0' + frac % 10);
    frac /= 10;
  }
  return p + 9;
}

char* putDouble(char* p, double v) {
  *p++ = ' ';
  return std::to_chars(p, p + 32, v).ptr;  // shortest exact round-trip form
}

}  // namespace

EcdWriter::EcdWriter(const fs::path& folder) : folder_(folder) {
  std::error_code ec;
  fs::create_directories(folder / "images", ec);
  if (ec) throw FileError((folder / "images").string(), "cannot create directory: " + ec.message());
  events_ = std::make_unique<File>(folder / "events.txt");
  imu_ = std::make_unique<File>(folder / "imu.txt");
  images_ = std::make_unique<File>(folder / "images.txt");
  ground_truth_ = std::make_unique<File>(folder / "groundtruth.txt");
}

EcdWriter::~EcdWriter() {
  try {
    close();
  } catch (const Error&) {
    // destructors must not throw; call close() to see the error
  }
}

void EcdWriter::write(const Batch& batch) {
  char buf[256];
  for (const Event& e : batch.events) {
    char* p = putSeconds(buf, e.t);
    *p++ = ' ';
    p = std::to_chars(p, p + 6, e.x).ptr;
    *p++ = ' ';
    p = std::to_chars(p, p + 6, e.y).ptr;
    *p++ = ' ';
    *p++ = e.polarity ? '1' : '0';
    *p++ = '\n';
    events_->put(buf, static_cast<std::size_t>(p - buf));
  }
  for (const ImuSample& s : batch.imu) {
    char* p = putSeconds(buf, s.t);
    for (int i = 0; i < 3; ++i) p = putDouble(p, s.acc[i]);
    for (int i = 0; i < 3; ++i) p = putDouble(p, s.gyro[i]);
    *p++ = '\n';
    imu_->put(buf, static_cast<std::size_t>(p - buf));
  }
  for (const Frame& f : batch.frames) {
    char name[64];
    std::snprintf(name, sizeof name, "images/frame_%08zu.png", frame_index_++);
    image::writePng(folder_ / name, f.image);
    char* p = putSeconds(buf, f.t);
    *p++ = ' ';
    const std::size_t n = std::strlen(name);
    std::memcpy(p, name, n);
    p += n;
    *p++ = '\n';
    images_->put(buf, static_cast<std::size_t>(p - buf));
  }
  for (const StampedPose& g : batch.ground_truth) {
    char* p = putSeconds(buf, g.t);
    const auto& t = g.pose.translation();
    const auto& q = g.pose.quaternion();
    for (double v : {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()}) p = putDouble(p, v);
    *p++ = '\n';
    ground_truth_->put(buf, static_cast<std::size_t>(p - buf));
  }
}

void EcdWriter::close() {
  for (auto* f : {events_.get(), imu_.get(), images_.get(), ground_truth_.get()})
    if (f) f->close();
}

}  // namespace efio::ecd
