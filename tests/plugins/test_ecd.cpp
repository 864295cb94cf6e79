#include <catch2/catch.hpp>

#include <fstream>

#include "efio/core/memory_source.hpp"
#include "efio/plugins/ecd/ecd_source.hpp"
#include "efio/plugins/ecd/ecd_writer.hpp"
#include "efio/plugins/ecd/line_parsers.hpp"
#include "efio/plugins/image/image_file.hpp"
#include "../test_helpers.hpp"
#include "fixtures.hpp"

using efio::Batch;
using efio::readAll;
using efio::test::smallSequence;
using efio::ecd::EcdSource;
namespace fs = std::filesystem;

namespace {

fs::path writeSequence(const std::string& name, const Batch& b) {
  const auto dir = efio::test::scratchDir(name);
  efio::ecd::EcdWriter writer(dir);
  writer.write(b);
  writer.close();
  return dir;
}

void writeText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

}  // namespace

TEST_CASE("an ECD folder written by efio reads back identically", "[ecd]") {
  const Batch original = smallSequence();
  const auto dir = writeSequence("ecd-roundtrip", original);
  EcdSource source(dir);
  CHECK(source.info().width == 240);
  CHECK(source.info().has_ground_truth);
  const Batch back = readAll(source);
  CHECK(back.events == original.events);
  CHECK(back.imu == original.imu);  // shortest round-trip formatting: exact doubles
  REQUIRE(back.frames.size() == original.frames.size());
  for (std::size_t i = 0; i < back.frames.size(); ++i) {
    CHECK(back.frames[i].t == original.frames[i].t);
    CHECK(cv::norm(back.frames[i].image, original.frames[i].image, cv::NORM_INF) == 0.0);
  }
  REQUIRE(back.ground_truth.size() == original.ground_truth.size());
  for (std::size_t i = 0; i < back.ground_truth.size(); ++i) {
    CHECK(back.ground_truth[i].t == original.ground_truth[i].t);
    CHECK((back.ground_truth[i].pose.matrix() - original.ground_truth[i].pose.matrix()).cwiseAbs().maxCoeff() < 1e-15);
  }
}

TEST_CASE("an ECD folder read without what a mode does not use: no events, or frames without images", "[ecd]") {
  const Batch original = smallSequence();
  const auto dir = writeSequence("ecd-partial", original);
  efio::ecd::EcdOptions no_events;
  no_events.read_events = false;
  EcdSource frames_only(dir, no_events);
  CHECK_FALSE(frames_only.info().has_events);
  const Batch without_events = readAll(frames_only);
  CHECK(without_events.events.empty());
  CHECK(without_events.imu == original.imu);
  CHECK(without_events.frames.size() == original.frames.size());

  // The frames' timestamps only (a clock): the image files are not even opened, except the
  // first, for the sensor size.
  REQUIRE(original.frames.size() > 2);
  for (const auto& entry : fs::directory_iterator(dir / "images"))
    if (entry.path().filename() != "frame_00000000.png") fs::remove(entry.path());
  efio::ecd::EcdOptions no_images;
  no_images.decode_frames = false;
  EcdSource timestamps(dir, no_images);
  CHECK(timestamps.info().width == 240);
  CHECK(timestamps.info().has_frames);
  const Batch clock = readAll(timestamps);
  CHECK(clock.events == original.events);
  REQUIRE(clock.frames.size() == original.frames.size());
  for (std::size_t i = 0; i < clock.frames.size(); ++i) {
    CHECK(clock.frames[i].t == original.frames[i].t);
    CHECK(clock.frames[i].image.empty());
  }
  EcdSource images(dir);  // and reading them, it fails at the first one missing
  CHECK_THROWS_WITH(readAll(images), Catch::Contains("cannot read image 'images/frame_00000001.png'"));
}

TEST_CASE("the real ECD excerpt with 17-digit timestamps reads completely", "[ecd][real-data]") {
  const fs::path dir = efio::test::sourcePath("../shared/reference/real-data/ecd-rotation-excerpts/boxes_rotation");
  if (!fs::exists(dir)) {
    WARN("real-data excerpts not found beside the checkout; skipped");
    return;
  }
  EcdSource source(dir);
  const Batch all = readAll(source);
  REQUIRE(all.events.size() == 30000);
  CHECK(all.events.front().t == 13'582'595'999);
  CHECK(all.events.back().t == 13'595'874'999);  // printed as 13.595874999000001
  CHECK_FALSE(source.info().has_imu);
}

TEST_CASE("event line parser: every kind of malformed line", "[ecd]") {
  using efio::ecd::LineError;
  efio::Event e;
  auto parse = [&](const char* line) { return efio::ecd::parseEventLine(line, 240, 180, e); };
  CHECK(parse("0.5 10 20 1") == LineError::None);
  CHECK(e.t == 500'000'000);
  CHECK(e.x == 10);
  CHECK(e.y == 20);
  CHECK(e.polarity);
  CHECK(parse("  ") == LineError::Blank);
  CHECK(parse("0.5 10 20") == LineError::Columns);
  CHECK(parse("0.5 10 20 1 4") == LineError::Columns);
  CHECK(parse("0.5 ten 20 1") == LineError::NotANumber);
  CHECK(parse("0.5 10.5 20 1") == LineError::NotANumber);
  CHECK(parse("x 10 20 1") == LineError::NotANumber);
  CHECK(parse("0.5 240 20 1") == LineError::OutOfSensor);
  CHECK(parse("0.5 10 180 1") == LineError::OutOfSensor);
  CHECK(parse("0.5 -1 20 1") == LineError::OutOfSensor);
  CHECK(parse("0.5 10 20 2") == LineError::BadPolarity);
  CHECK(parse("0.5 10 20 -1") == LineError::BadPolarity);
}

TEST_CASE("the in-buffer event parser takes only lines the line parser gives the same event for", "[ecd]") {
  using efio::ecd::LineError;
  using efio::ecd::parseEventInBuffer;
  // Taken: each must give parseEventLine's event, using exactly its line and '\n'.
  for (const std::string line : {"0.5 10 20 1", "13.595874999000001 239 179 0", "0 0 0 0", "1.5e-3 7 8 1", "007.250 012 00019 1",
                                 "9223372036.854775807 1 2 0", "0.5 10 20 01"}) {
    INFO(line);
    efio::Event fast, slow;
    REQUIRE(parseEventInBuffer(line + "\n0.6 1 1 1\n", 240, 180, fast) == line.size() + 1);
    REQUIRE(efio::ecd::parseEventLine(line, 240, 180, slow) == LineError::None);
    CHECK(fast == slow);
  }
  // Declined: the caller then reads the line whole (parseEventLine accepts some of these,
  // reports the others).
  for (const std::string text : {"0.5 10 20 1", "0.5 10 20 1\r\n", " 0.5 10 20 1\n", "0.5\t10 20 1\n", "0.5  10 20 1\n", "# 0.5 10 20 1\n",
                                 "\n", "+0.5 10 20 1\n", "0.5 10 20 1 \n", "0.5 240 20 1\n", "0.5 10 180 1\n", "0.5 10 20 2\n",
                                 "0.5 -1 20 1\n", "0.5 000010 20 1\n", "x 10 20 1\n", "0.5 10 20\n", "99999999999 1 2 1\n", ".5 1 2 1\n", ""}) {
    INFO(text);
    efio::Event e;
    CHECK(parseEventInBuffer(text, 240, 180, e) == 0);
  }
}

TEST_CASE("events.txt in every form the line parser accepts reads back in order, with the line of an error right", "[ecd]") {
  const auto dir = efio::test::scratchDir("ecd-forms");
  writeText(dir / "events.txt",
            "# comment\n0.1 1 2 1\n\n0.2\t3 4 0\r\n  0.3 5 6 1\n0.4 7 8 01\n0.4 9 10 0\n0.5 11 12 1 \n0.6 13 14 1\n0.55 1 1 1\n");
  EcdSource source(dir);
  std::vector<efio::Event> got;
  try {
    readAll(source, [&](const Batch& b) { got.insert(got.end(), b.events.begin(), b.events.end()); });
    FAIL("the time going backwards on line 10 was not reported");
  } catch (const efio::FileError& e) {
    CHECK(std::string(e.what()) == (dir / "events.txt").string() +
                                       ":10: timestamp 0.550000000 s goes backwards from the previous line's 0.600000000 s");
  }
  efio::ecd::EcdOptions tolerant;
  tolerant.tolerate_disorder = true;
  EcdSource again(dir, tolerant);
  const Batch all = readAll(again);
  REQUIRE(all.events.size() == 7);
  const int xs[] = {1, 3, 5, 7, 9, 11, 13};
  for (std::size_t i = 0; i < all.events.size(); ++i) CHECK(all.events[i].x == xs[i]);
  CHECK(all.events[3].polarity);  // "01"
  CHECK(all.events[4].t == all.events[3].t);  // equal times are allowed for events
  CHECK(again.dropped().events == 1);
}

TEST_CASE("bad ECD input gives a clear error naming file and line", "[ecd]") {
  const Batch original = smallSequence();
  auto expectError = [](const fs::path& dir, const std::string& message) {
    CHECK_THROWS_WITH(readAll(*std::make_unique<EcdSource>(dir)), message);
  };
  SECTION("not a folder") {
    CHECK_THROWS_WITH(EcdSource("/nonexistent/efio"), "/nonexistent/efio: not a directory (expected an ECD sequence folder)");
  }
  SECTION("missing events.txt") {
    const auto dir = writeSequence("ecd-missing", original);
    fs::remove(dir / "events.txt");
    fs::remove(dir / "images.txt");
    CHECK_THROWS_WITH(EcdSource(dir), (dir / "events.txt").string() + ": missing (an ECD folder needs events.txt)");
  }
  SECTION("empty events.txt") {
    const auto dir = writeSequence("ecd-empty", original);
    writeText(dir / "events.txt", "");
    CHECK_THROWS_WITH(EcdSource(dir), (dir / "events.txt").string() + ": no events (the file is empty)");
  }
  SECTION("malformed event lines") {
    const auto dir = writeSequence("ecd-malformed", original);
    const std::string ev = (dir / "events.txt").string();
    writeText(ev, "1.0 1 2 1\n1.1 1 2\n");
    expectError(dir, ev + ":2: expected 't x y p'");
    writeText(ev, "1.0 1 2 1\n1.1 a 2 0\n");
    expectError(dir, ev + ":2: not a number where 't x y p' expects one");
    writeText(ev, "1.0 1 2 1\n\n1.1 240 2 0\n");
    expectError(dir, ev + ":3: event outside the 240x180 sensor: '1.1 240 2 0'");
    writeText(ev, "1.0 1 2 1\n1.1 3 2 7\n");
    expectError(dir, ev + ":2: polarity must be 0 or 1");
    writeText(ev, "1.0 1 2 1\n0.9 3 2 1\n");
    expectError(dir, ev + ":2: timestamp 0.900000000 s goes backwards from the previous line's 1.000000000 s");
  }
  SECTION("NaN in IMU") {
    const auto dir = writeSequence("ecd-imu-nan", original);
    const std::string imu = (dir / "imu.txt").string();
    writeText(imu, "1.0 0 0 9.81 0 0 0\n1.001 0 nan 9.81 0 0 0\n");
    expectError(dir, imu + ":2: NaN or infinite value");
    writeText(imu, "1.0 0 0 9.81 0 0\n");
    CHECK_THROWS_WITH(EcdSource(dir), imu + ":1: expected 't ax ay az gx gy gz'");
  }
  SECTION("an images.txt line whose PNG is missing, not an image, truncated or of the wrong size") {
    const auto dir = writeSequence("ecd-images", original);
    const std::string images = (dir / "images.txt").string();
    fs::remove(dir / "images" / "frame_00000001.png");
    expectError(dir, images + ":2: cannot read image 'images/frame_00000001.png'");
    writeText(dir / "images" / "frame_00000001.png", "P5 240 180 255\n");
    expectError(dir, images + ":2: cannot read image 'images/frame_00000001.png': not a PNG or JPEG image");
    efio::image::writePng(dir / "images" / "frame_00000001.png", cv::Mat(180, 240, CV_8UC1, cv::Scalar(7)));
    fs::resize_file(dir / "images" / "frame_00000001.png", 60);  // the header and the start of the pixels
    CHECK_THROWS_WITH(readAll(*std::make_unique<EcdSource>(dir)),
                      Catch::StartsWith(images + ":2: cannot read image 'images/frame_00000001.png': corrupt or truncated PNG: "));
    efio::image::writePng(dir / "images" / "frame_00000001.png", cv::Mat(260, 346, CV_8UC1, cv::Scalar(0)));
    expectError(dir, images + ":2: image 'images/frame_00000001.png' is 346x260, expected 240x180");
  }
  SECTION("tolerant mode drops and counts lines that go backwards") {
    const auto dir = writeSequence("ecd-tolerant", original);
    writeText(dir / "events.txt", "1.0 1 2 1\n0.9 3 2 1\n1.0 4 2 1\n1.2 5 5 0\n");
    efio::ecd::EcdOptions o;
    o.tolerate_disorder = true;
    EcdSource source(dir, o);
    const Batch all = readAll(source);
    CHECK(all.events.size() == 3);
    CHECK(source.dropped().events == 1);
  }
}

TEST_CASE("a gap of days between the streams is skipped, not stepped through batch by batch (found by fuzz_ecd)", "[ecd]") {
  // The IMU at 1 ms, one event 69 days later: with 10 ms batches that was 6e8 empty
  // batches, a hang.
  const auto dir = efio::test::scratchDir("ecd-far-apart");
  writeText(dir / "imu.txt", "0.001 0 0 0 0 0 9.8\n0.002 0 0 0 0 0 9.8\n");
  writeText(dir / "events.txt", "6000001 11 20 1\n");
  EcdSource source(dir);
  std::size_t batches = 0, events = 0, imu = 0;
  while (auto b = source.next()) {
    ++batches;
    events += b->events.size();
    imu += b->imu.size();
    REQUIRE(batches < 10);
  }
  CHECK(events == 1);
  CHECK(imu == 2);
}
