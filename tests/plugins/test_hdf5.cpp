// The HDF5 source on files written here with libhdf5 itself (not through efio's writer) in
// the MVSEC, DSEC and M3ED layouts, compressed as those datasets ship them, and the MVSEC
// writer read back exactly.
#include <catch2/catch.hpp>
#include <dlfcn.h>
#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "efio/core/memory_source.hpp"
#include "efio/plugins/hdf5/hdf5_source.hpp"
#include "efio/plugins/hdf5/mvsec_writer.hpp"
#include "../test_helpers.hpp"
#include "fixtures.hpp"

using efio::Batch;
using efio::readAll;
using efio::hdf5::Hdf5Options;
using efio::hdf5::Hdf5Source;
using efio::hdf5::Layout;
namespace fs = std::filesystem;

namespace {

enum class Filter { None, Deflate, BloscZstd, Lz4 };
constexpr H5Z_filter_t kBlosc = 32001, kLz4 = 32004;  // the registered HDF5 filter ids

// An HDF5 file written with the C API: datasets of any type, shape and filter.
class H5Out {
 public:
  explicit H5Out(const fs::path& path) : file_(H5Fcreate(path.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT)) {
    REQUIRE(file_ >= 0);
  }
  ~H5Out() { H5Fclose(file_); }
  H5Out(const H5Out&) = delete;
  H5Out& operator=(const H5Out&) = delete;

  template <class T>
  void put(const std::string& name, hid_t file_type, hid_t memory_type, std::vector<hsize_t> dims, const std::vector<T>& data,
           Filter filter = Filter::None) {
    const hid_t space = dims.empty() ? H5Screate(H5S_SCALAR) : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    const hid_t create = H5Pcreate(H5P_DATASET_CREATE);
    if (filter != Filter::None && !dims.empty() && dims[0] > 0) {
      std::vector<hsize_t> chunk = dims;
      // Small chunks, so that reads cross them; Blosc's are larger (it fails on a few bytes).
      chunk[0] = std::min<hsize_t>(dims[0], filter == Filter::BloscZstd ? 1000 : 7);
      H5Pset_chunk(create, static_cast<int>(chunk.size()), chunk.data());
      if (filter == Filter::Deflate) H5Pset_deflate(create, 6);
      if (filter == Filter::BloscZstd) {
        const unsigned values[7] = {0, 0, 0, 0, 5, 1, 5};  // level 5, byte shuffle, Zstd (DSEC's choice)
        REQUIRE(H5Pset_filter(create, kBlosc, H5Z_FLAG_MANDATORY, 7, values) >= 0);
      }
      if (filter == Filter::Lz4) REQUIRE(H5Pset_filter(create, kLz4, H5Z_FLAG_MANDATORY, 0, nullptr) >= 0);
    }
    const hid_t links = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(links, 1);
    const hid_t d = H5Dcreate2(file_, name.c_str(), file_type, space, links, create, H5P_DEFAULT);
    REQUIRE(d >= 0);
    if (!data.empty()) REQUIRE(H5Dwrite(d, memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) >= 0);
    REQUIRE(H5Dclose(d) >= 0);  // where a filter's failure shows
    H5Pclose(links);
    H5Pclose(create);
    H5Sclose(space);
  }
  void doubles(const std::string& name, std::vector<hsize_t> dims, const std::vector<double>& v, Filter f = Filter::None) {
    put(name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, std::move(dims), v, f);
  }

 private:
  hid_t file_;
};

// MVSEC's data file: events (x, y, t [s], p) and, when given, IMU and two 6x4 images.
struct Mvsec {
  std::vector<double> events;  // rows of 4
  std::vector<double> imu, imu_ts;
  std::vector<std::uint8_t> images;
  std::vector<double> image_ts;
  fs::path write(const fs::path& dir, const std::string& name = "seq_data.hdf5") const {
    const fs::path path = dir / name;
    H5Out f(path);
    f.doubles("/davis/left/events", {events.size() / 4, 4}, events, Filter::Deflate);
    if (!imu_ts.empty()) {
      f.doubles("/davis/left/imu", {imu.size() / 6, 6}, imu);
      f.doubles("/davis/left/imu_ts", {imu_ts.size()}, imu_ts);
    }
    if (!image_ts.empty()) {
      f.put("/davis/left/image_raw", H5T_STD_U8LE, H5T_NATIVE_UINT8, {image_ts.size(), 4, 6}, images, Filter::Deflate);
      f.doubles("/davis/left/image_raw_ts", {image_ts.size()}, image_ts);
    }
    return path;
  }
};

// A valid MVSEC file on the epoch clock (as MVSEC's are), 346x260 from its images.
Mvsec validMvsec() {
  Mvsec m;
  const double t0 = 1506117000.0;
  m.events = {10, 20, t0 + 0.000100, 1, 345, 259, t0 + 0.000101, -1, 0, 0, t0 + 0.000101, 1, 7, 8, t0 + 0.002500, -1};
  m.imu = {0.1, -9.8, 0.2, 0.01, 0.02, 0.03, 0.2, -9.7, 0.3, -0.01, 0.0, 0.5};
  m.imu_ts = {t0, t0 + 0.001};
  m.image_ts = {t0 + 0.0005, t0 + 0.0505};
  m.images.resize(2 * 4 * 6);
  for (std::size_t i = 0; i < m.images.size(); ++i) m.images[i] = static_cast<std::uint8_t>(i * 5);
  return m;
}

}  // namespace

TEST_CASE("HDF5, MVSEC layout: events, IMU, images and the _gt file's poses, on the epoch clock", "[hdf5]") {
  const auto dir = efio::test::scratchDir("hdf5-mvsec");
  Mvsec m = validMvsec();
  // 346x260 images as MVSEC's DAVIS 346 gives them: the sensor size comes from them.
  m.images.assign(2 * 260 * 346, 0);
  for (std::size_t i = 0; i < m.images.size(); ++i) m.images[i] = static_cast<std::uint8_t>((i * 7) % 251);
  const fs::path path = dir / "outdoor_data.hdf5";
  {
    H5Out f(path);
    f.doubles("/davis/left/events", {4, 4}, m.events, Filter::Deflate);
    f.doubles("/davis/left/imu", {2, 6}, m.imu);
    f.doubles("/davis/left/imu_ts", {2}, m.imu_ts);
    f.put("/davis/left/image_raw", H5T_STD_U8LE, H5T_NATIVE_UINT8, {2, 260, 346}, m.images, Filter::Deflate);
    f.doubles("/davis/left/image_raw_ts", {2}, m.image_ts);
  }
  const Eigen::Matrix3d R = efio::SO3::exp(Eigen::Vector3d(0.1, -0.2, 0.3)).matrix();
  {
    H5Out g(dir / "outdoor_gt.hdf5");
    std::vector<double> poses;
    for (int k = 0; k < 2; ++k)
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) poses.push_back(r < 3 && c < 3 ? R(r, c) : r == 3 ? (c == 3 ? 1.0 : 0.0) : 1.5 * k + r);
    g.doubles("/davis/left/pose", {2, 4, 4}, poses);
    g.doubles("/davis/left/pose_ts", {2}, {m.imu_ts[0], m.imu_ts[0] + 0.01});
  }
  CHECK(Hdf5Source::detect(path));
  Hdf5Source source(path);
  CHECK(source.layout() == Layout::Mvsec);
  CHECK(source.info().width == 346);
  CHECK(source.info().height == 260);
  CHECK(source.info().has_events);
  CHECK(source.info().has_imu);
  CHECK(source.info().has_frames);
  CHECK(source.info().has_ground_truth);
  REQUIRE(source.files().size() == 2);
  CHECK(source.files()[1] == dir / "outdoor_gt.hdf5");
  const Batch all = readAll(source);

  // Seconds since 1970 as doubles carry ~0.2 µs: each time is the microsecond it was written as.
  const efio::Timestamp t0 = 1506117000LL * 1'000'000'000;
  const auto near = [](efio::Timestamp got, efio::Timestamp want) { return std::llabs(got - want) <= 250; };
  REQUIRE(all.events.size() == 4);
  const efio::Timestamp event_us[4] = {100, 101, 101, 2500};
  for (int i = 0; i < 4; ++i) {
    INFO("event " << i);
    CHECK(near(all.events[i].t, t0 + event_us[i] * 1000));
    CHECK(all.events[i].x == m.events[i * 4]);
    CHECK(all.events[i].y == m.events[i * 4 + 1]);
    CHECK(all.events[i].polarity == (m.events[i * 4 + 3] > 0));
  }
  REQUIRE(all.imu.size() == 2);
  CHECK(all.imu[0].t == t0);
  CHECK(all.imu[1].acc == Eigen::Vector3d(0.2, -9.7, 0.3));
  CHECK(all.imu[1].gyro == Eigen::Vector3d(-0.01, 0.0, 0.5));
  REQUIRE(all.frames.size() == 2);
  CHECK(near(all.frames[1].t, t0 + 50'500'000));
  REQUIRE(all.frames[1].image.cols == 346);
  REQUIRE(all.frames[1].image.rows == 260);
  CHECK(all.frames[1].image.at<std::uint8_t>(3, 5) == static_cast<std::uint8_t>(((260 * 346 + 3 * 346 + 5) * 7) % 251));
  REQUIRE(all.ground_truth.size() == 2);
  CHECK(near(all.ground_truth[1].t, t0 + 10'000'000));
  CHECK((all.ground_truth[1].pose.rotationMatrix() - R).norm() < 1e-12);
  CHECK(all.ground_truth[1].pose.translation() == Eigen::Vector3d(1.5, 2.5, 3.5));
}

TEST_CASE("HDF5: efio's MVSEC writer and the source give back a sequence exactly, any block size", "[hdf5]") {
  const auto dir = efio::test::scratchDir("hdf5-writer");
  const Batch all = efio::test::smallSequence();
  const fs::path path = dir / "small_data.hdf5";
  {
    efio::hdf5::MvsecWriter w(path, 240, 180);
    efio::test::writeSliced(w, all);
    w.close();
  }
  REQUIRE(fs::is_regular_file(dir / "small_gt.hdf5"));
  for (std::size_t block : {std::size_t{1} << 16, std::size_t{3}}) {
    INFO("block of " << block << " rows");
    Hdf5Options o;
    o.block_rows = block;
    Hdf5Source source(path, o);
    CHECK(source.info().width == 240);
    CHECK(source.info().height == 180);
    efio::test::checkSame(readAll(source), all);
  }
}

TEST_CASE("HDF5, DSEC layout: x, y, t [µs], p columns, t_offset, Blosc/Zstd as DSEC ships them", "[hdf5]") {
  const auto dir = efio::test::scratchDir("hdf5-dsec");
  // The Blosc filter is a plugin (Debian's hdf5-filter-plugin-blosc-serial, which the set-up installs).
  REQUIRE(H5Zfilter_avail(kBlosc) > 0);
  // libblosc keeps a global context it never frees, and HDF5 unloads the plugin, and with
  // it libblosc, at exit: LeakSanitizer then finds the context unreachable (CI's ASan
  // stage). Held loaded, its globals keep it reachable, as they did while OpenCV's
  // imgcodecs loaded libblosc too (through GDAL).
  static void* const blosc = dlopen("libblosc.so.1", RTLD_NOW | RTLD_NODELETE);
  REQUIRE(blosc != nullptr);
  const std::int64_t offset_us = 52'000'123;
  const std::size_t n = 3000;  // three Blosc chunks, the last one partial
  std::vector<std::uint16_t> x(n), y(n);
  std::vector<std::uint32_t> t(n);
  std::vector<std::uint8_t> p(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = static_cast<std::uint16_t>((i * 37) % 640);
    y[i] = static_cast<std::uint16_t>((i * 11) % 480);
    t[i] = static_cast<std::uint32_t>(3 + 7 * (i / 2));  // pairs at equal times
    p[i] = static_cast<std::uint8_t>(i % 2);
  }
  x[1] = 639;
  y[1] = 479;
  const fs::path path = dir / "events.h5";
  {
    H5Out f(path);
    f.put("/events/x", H5T_STD_U16LE, H5T_NATIVE_UINT16, {n}, x, Filter::BloscZstd);
    f.put("/events/y", H5T_STD_U16LE, H5T_NATIVE_UINT16, {n}, y, Filter::BloscZstd);
    f.put("/events/t", H5T_STD_U32LE, H5T_NATIVE_UINT32, {n}, t, Filter::BloscZstd);
    f.put("/events/p", H5T_STD_U8LE, H5T_NATIVE_UINT8, {n}, p, Filter::BloscZstd);
    f.put("/ms_to_idx", H5T_STD_U64LE, H5T_NATIVE_UINT64, {2}, std::vector<std::uint64_t>{0, 286});
    f.put("/t_offset", H5T_STD_I64LE, H5T_NATIVE_INT64, {}, std::vector<std::int64_t>{offset_us});
  }
  SECTION("the sensor size given") {
    Hdf5Options o;
    o.width = 640;
    o.height = 480;
    o.block_rows = 1024;
    Hdf5Source source(path, o);
    CHECK(source.layout() == Layout::Dsec);
    CHECK(source.info().has_events);
    CHECK_FALSE(source.info().has_imu);
    const Batch all = readAll(source);
    REQUIRE(all.events.size() == n);
    for (std::size_t i = 0; i < n; ++i) {
      INFO("event " << i);
      CHECK(all.events[i].t == (offset_us + t[i]) * 1000);
      CHECK(all.events[i].x == x[i]);
      CHECK(all.events[i].y == y[i]);
      CHECK(all.events[i].polarity == (p[i] == 1));
    }
  }
  SECTION("no size: the error says how to give it") {
    CHECK_THROWS_WITH(Hdf5Source(path), path.string() + ": the file gives no sensor size (DSEC's events.h5 does not store it); "
                                                        "give --width and --height");
  }
}

TEST_CASE("HDF5, M3ED layout: Prophesee columns with calib/resolution, the OVC IMU, LZ4-compressed", "[hdf5]") {
  const auto dir = efio::test::scratchDir("hdf5-m3ed");
  REQUIRE(H5Zfilter_avail(kLz4) > 0);  // Debian's hdf5-filter-plugin
  const fs::path path = dir / "car.h5";
  const std::vector<std::int64_t> t = {10, 20, 20, 35}, x = {1279, 0, 4, 5}, y = {719, 0, 6, 7}, p = {1, 0, 0, 1};
  {
    H5Out f(path);
    f.put("/prophesee/left/x", H5T_STD_U16LE, H5T_NATIVE_INT64, {4}, x, Filter::Lz4);
    f.put("/prophesee/left/y", H5T_STD_U16LE, H5T_NATIVE_INT64, {4}, y, Filter::Lz4);
    f.put("/prophesee/left/t", H5T_STD_I64LE, H5T_NATIVE_INT64, {4}, t, Filter::Lz4);
    f.put("/prophesee/left/p", H5T_STD_I8LE, H5T_NATIVE_INT64, {4}, p, Filter::Lz4);
    f.put("/prophesee/left/calib/resolution", H5T_STD_I32LE, H5T_NATIVE_INT64, {2}, std::vector<std::int64_t>{1280, 720});
    f.put("/ovc/imu/accel", H5T_IEEE_F32LE, H5T_NATIVE_DOUBLE, {2, 3}, std::vector<double>{0.5, -9.75, 0.25, 0, 0, 0});
    f.put("/ovc/imu/omega", H5T_IEEE_F32LE, H5T_NATIVE_DOUBLE, {2, 3}, std::vector<double>{0.125, 0, -1, 0, 0, 0});
    f.put("/ovc/imu/ts", H5T_STD_I64LE, H5T_NATIVE_INT64, {2}, std::vector<std::int64_t>{5, 1005});
  }
  Hdf5Source source(path);
  CHECK(source.layout() == Layout::M3ed);
  CHECK(source.info().width == 1280);
  CHECK(source.info().height == 720);
  CHECK(source.info().has_imu);
  const Batch all = readAll(source);
  REQUIRE(all.events.size() == 4);
  for (std::size_t i = 0; i < 4; ++i)
    CHECK(all.events[i] == efio::Event{t[i] * 1000, static_cast<std::uint16_t>(x[i]), static_cast<std::uint16_t>(y[i]), p[i] == 1});
  REQUIRE(all.imu.size() == 2);
  CHECK(all.imu[0].t == 5000);
  CHECK(all.imu[1].t == 1'005'000);
  CHECK(all.imu[0].acc == Eigen::Vector3d(0.5, -9.75, 0.25));
  CHECK(all.imu[0].gyro == Eigen::Vector3d(0.125, 0, -1));
}

TEST_CASE("HDF5: bad files give errors naming the file, the dataset and the row", "[hdf5][errors]") {
  const auto dir = efio::test::scratchDir("hdf5-errors");
  const auto errorOf = [](const fs::path& path, Hdf5Options o = {}) -> std::string {
    try {
      Hdf5Source source(path, o);
      readAll(source);
    } catch (const efio::Error& e) {
      return e.what();
    }
    return "no error";
  };
  const std::string events = "dataset '/davis/left/events'";
  const double t0 = 1.0;

  SECTION("not HDF5") {
    std::ofstream(dir / "text.h5") << "t x y p\n";
    CHECK(errorOf(dir / "text.h5") == (dir / "text.h5").string() + ": not an HDF5 file (no HDF5 signature)");
  }
  SECTION("truncated") {
    const fs::path whole = validMvsec().write(dir, "whole.hdf5");
    std::ifstream in(whole, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    const fs::path cut = dir / "cut.hdf5";
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    CHECK_THROWS_WITH(readAll(*std::make_unique<Hdf5Source>(cut)), Catch::StartsWith(cut.string() + ": "));
  }
  SECTION("no known layout") {
    const fs::path path = dir / "other.h5";
    { H5Out(path).doubles("/something/else", {2}, {1, 2}); }
    CHECK(errorOf(path) == path.string() + ": an HDF5 file of no layout efio reads (MVSEC: /davis/left/events; DSEC: "
                                           "/events/t; M3ED: /prophesee/left/t)");
  }
  Mvsec m = validMvsec();
  Hdf5Options size;  // the 6x4 images of validMvsec() are too small for its events: give none
  const auto without_images = [&] {
    m.images.clear();
    m.image_ts.clear();
    size.width = 346;
    size.height = 260;
  };
  SECTION("events not N x 4") {
    without_images();
    m.events.resize(12);
    const fs::path path = dir / "seq_data.hdf5";
    {
      H5Out f(path);
      f.doubles("/davis/left/events", {4, 3}, m.events);
    }
    CHECK(errorOf(path, size) == path.string() + ": " + events + ": expected N x 4 rows of x, y, t [s], p");
  }
  SECTION("an event outside the sensor") {
    without_images();
    m.events[4] = 346;
    CHECK(errorOf(m.write(dir), size) == (dir / "seq_data.hdf5").string() + ": " + events + " row 1: x = 346 is not a pixel of the 346x260 sensor");
  }
  SECTION("a fractional pixel") {
    without_images();
    m.events[9] = 2.5;
    CHECK(errorOf(m.write(dir), size) == (dir / "seq_data.hdf5").string() + ": " + events + " row 2: y = 2.5 is not a pixel of the 346x260 sensor");
  }
  SECTION("a NaN timestamp") {
    without_images();
    m.events[6] = std::numeric_limits<double>::quiet_NaN();
    CHECK(errorOf(m.write(dir), size) == (dir / "seq_data.hdf5").string() + ": " + events + " row 1: the timestamp is NaN, infinite or out of range");
  }
  SECTION("a polarity of 2") {
    without_images();
    m.events[15] = 2;
    CHECK(errorOf(m.write(dir), size) == (dir / "seq_data.hdf5").string() + ": " + events + " row 3: polarity 2 (expected 1 for ON, 0 or -1 for OFF)");
  }
  SECTION("events back in time: an error, or dropped and counted when tolerated") {
    without_images();
    m.events = {1, 1, t0 + 0.003, 1, 1, 1, t0 + 0.002, 1, 1, 1, t0 + 0.004, 1};
    m.imu.clear();
    m.imu_ts.clear();
    const fs::path path = m.write(dir);
    CHECK(errorOf(path, size) == path.string() + ": " + events + " row 1: timestamp 1.002000000 s goes back from the previous row's 1.003000000 s");
    Hdf5Options tolerant = size;
    tolerant.tolerate_disorder = true;
    Hdf5Source source(path, tolerant);
    CHECK(readAll(source).events.size() == 2);
    CHECK(source.dropped().events == 1);
  }
  SECTION("IMU rows and timestamps of different lengths") {
    without_images();
    m.imu_ts.push_back(t0 + 1);
    const fs::path path = m.write(dir);
    CHECK(errorOf(path, size) == path.string() + ": dataset '/davis/left/imu' has 2 rows but '/davis/left/imu_ts' has 3");
  }
  SECTION("IMU timestamps missing") {
    without_images();
    const fs::path path = dir / "seq_data.hdf5";
    {
      H5Out f(path);
      f.doubles("/davis/left/events", {4, 4}, m.events);
      f.doubles("/davis/left/imu", {2, 6}, m.imu);
    }
    CHECK(errorOf(path, size) == path.string() + ": no dataset '/davis/left/imu_ts'");
  }
  SECTION("a repeated IMU time") {
    without_images();
    m.imu_ts[1] = m.imu_ts[0];
    const fs::path path = m.write(dir);
    CHECK_THROWS_WITH(readAll(*std::make_unique<Hdf5Source>(path, size)),
                      Catch::StartsWith(path.string() + ": dataset '/davis/left/imu_ts' row 1: timestamp ") && Catch::Contains(" repeats the previous row's "));
  }
  SECTION("16-bit images") {
    const fs::path path = dir / "seq_data.hdf5";
    {
      H5Out f(path);
      f.doubles("/davis/left/events", {4, 4}, m.events);
      f.put("/davis/left/image_raw", H5T_STD_U16LE, H5T_NATIVE_UINT16, {1, 260, 346}, std::vector<std::uint16_t>(260 * 346));
      f.doubles("/davis/left/image_raw_ts", {1}, {t0});
    }
    CHECK(errorOf(path) == path.string() + ": dataset '/davis/left/image_raw': expected N x height x width 8-bit images");
  }
  SECTION("images beyond 8192 pixels a side (a shape no camera gives: an image would take gigabytes)") {
    const fs::path path = dir / "seq_data.hdf5";
    {
      H5Out f(path);
      f.doubles("/davis/left/events", {4, 4}, m.events);
      f.put("/davis/left/image_raw", H5T_STD_U8LE, H5T_NATIVE_UINT8, {1, 9000, 2}, std::vector<std::uint8_t>(18000));
      f.doubles("/davis/left/image_raw_ts", {1}, {t0});
    }
    CHECK(errorOf(path) == path.string() + ": dataset '/davis/left/image_raw': images of 2x9000 pixels (efio reads up to 8192x8192)");
  }
  SECTION("IMU rows of another width") {
    without_images();
    const fs::path path = dir / "seq_data.hdf5";
    {
      H5Out f(path);
      f.doubles("/davis/left/events", {4, 4}, m.events);
      f.doubles("/davis/left/imu", {2, 7}, std::vector<double>(14));
      f.doubles("/davis/left/imu_ts", {2}, m.imu_ts);
    }
    CHECK(errorOf(path, size) == path.string() + ": dataset '/davis/left/imu': expected rows of 6 floating-point numbers");
  }
  SECTION("no images and no size given") {
    without_images();
    const fs::path path = m.write(dir);
    CHECK(errorOf(path) == path.string() + ": the file gives no sensor size (no /davis/left/image_raw); give --width and --height");
  }
  SECTION("a ground-truth pose that is not rigid") {
    without_images();
    const fs::path path = m.write(dir);
    {
      H5Out g(dir / "seq_gt.hdf5");
      std::vector<double> pose = {2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
      g.doubles("/davis/left/pose", {1, 4, 4}, pose);
      g.doubles("/davis/left/pose_ts", {1}, {t0});
    }
    CHECK(errorOf(path, size) == (dir / "seq_gt.hdf5").string() +
                                     ": dataset '/davis/left/pose' row 0: not a rigid transform (NaN, or a rotation that is not orthonormal)");
  }
}

#ifdef EFIO_INSPECT_BIN
TEST_CASE("efio_inspect reads MVSEC-layout HDF5 and names the layout and the ground-truth file", "[hdf5][inspect]") {
  const auto dir = efio::test::scratchDir("hdf5-inspect");
  {
    efio::hdf5::MvsecWriter w(dir / "small_data.hdf5", 240, 180);
    efio::test::writeSliced(w, efio::test::smallSequence());
    w.close();
  }
  const auto r = efio::test::runProgram(EFIO_INSPECT_BIN, (dir / "small_data.hdf5").string());
  INFO(r.output);
  CHECK(r.status == 0);
  CHECK_THAT(r.output, Catch::Contains("sensor 240x180"));
  CHECK_THAT(r.output, Catch::Contains("events                5000      1.000000000      1.099984999"));
  CHECK_THAT(r.output, Catch::Contains("HDF5, MVSEC layout; ground truth from small_gt.hdf5"));
  CHECK_THAT(r.output, Catch::Contains("ground truth            20"));
}
#endif
