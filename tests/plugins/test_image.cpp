// PNG and JPEG files (plugins/image): exact round trips, OpenCV's pixel conventions, and
// a clear error for every way a file can be wrong.
#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include <jpeglib.h>  // after <cstdio>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "efio/plugins/image/image_file.hpp"
#include "../test_helpers.hpp"

namespace fs = std::filesystem;
using efio::image::read;
using efio::image::writePng;

namespace {

bool same(const cv::Mat& a, const cv::Mat& b) {
  return a.type() == b.type() && a.size() == b.size() && cv::norm(a, b, cv::NORM_INF) == 0;
}

// A JPEG of `image` (8-bit grey, BGR, or 4 channels as CMYK) at quality 100, written with libjpeg itself.
void writeJpeg(const fs::path& path, const cv::Mat& image) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  REQUIRE(f);
  jpeg_compress_struct c{};
  jpeg_error_mgr err{};
  c.err = jpeg_std_error(&err);
  jpeg_create_compress(&c);
  jpeg_stdio_dest(&c, f);
  c.image_width = static_cast<JDIMENSION>(image.cols);
  c.image_height = static_cast<JDIMENSION>(image.rows);
  c.input_components = image.channels();
  c.in_color_space = image.channels() == 1 ? JCS_GRAYSCALE : image.channels() == 4 ? JCS_CMYK : JCS_RGB;
  jpeg_set_defaults(&c);
  jpeg_set_quality(&c, 100, TRUE);
  jpeg_start_compress(&c, TRUE);
  cv::Mat rgb = image.clone();
  if (image.channels() == 3) cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB);
  while (c.next_scanline < c.image_height) {
    JSAMPROW row = rgb.ptr(static_cast<int>(c.next_scanline));
    jpeg_write_scanlines(&c, &row, 1);
  }
  jpeg_finish_compress(&c);
  jpeg_destroy_compress(&c);
  std::fclose(f);
}

}  // namespace

TEST_CASE("PNG files read back exactly what was written: grey, BGR, 16-bit; alpha is dropped", "[image]") {
  const fs::path dir = efio::test::scratchDir("image-png");
  cv::Mat grey(37, 53, CV_8UC1), bgr(20, 30, CV_8UC3), deep(11, 13, CV_16UC1), bgra(9, 7, CV_8UC4);
  cv::randu(grey, 0, 256);
  cv::randu(bgr, 0, 256);
  cv::randu(deep, 0, 65536);
  deep.at<std::uint16_t>(0, 0) = 65535;  // both bytes of a 16-bit value, in the right order
  deep.at<std::uint16_t>(0, 1) = 258;
  cv::randu(bgra, 0, 256);
  writePng(dir / "grey.png", grey);
  writePng(dir / "bgr.png", bgr);
  writePng(dir / "deep.png", deep);
  writePng(dir / "bgra.png", bgra);
  CHECK(same(read(dir / "grey.png"), grey));
  CHECK(same(read(dir / "bgr.png"), bgr));
  const cv::Mat d = read(dir / "deep.png");
  CHECK(same(d, deep));
  CHECK(d.at<std::uint16_t>(0, 1) == 258);
  cv::Mat without_alpha;
  cv::cvtColor(bgra, without_alpha, cv::COLOR_BGRA2BGR);
  CHECK(same(read(dir / "bgra.png"), without_alpha));
  // The file is told by its bytes, not its name.
  fs::copy_file(dir / "bgr.png", dir / "bgr.jpg", fs::copy_options::overwrite_existing);
  CHECK(same(read(dir / "bgr.jpg"), bgr));
}

TEST_CASE("JPEG files are read in BGR or grey, as OpenCV reads them", "[image]") {
  const fs::path dir = efio::test::scratchDir("image-jpeg");
  writeJpeg(dir / "grey.jpg", cv::Mat(16, 24, CV_8UC1, cv::Scalar(100)));
  const cv::Mat g = read(dir / "grey.jpg");
  REQUIRE(g.type() == CV_8UC1);
  CHECK(g.size() == cv::Size(24, 16));
  CHECK(cv::norm(g, cv::Mat(16, 24, CV_8UC1, cv::Scalar(100)), cv::NORM_INF) == 0);  // a flat block is exact
  writeJpeg(dir / "colour.jpg", cv::Mat(16, 16, CV_8UC3, cv::Scalar(30, 120, 200)));
  const cv::Mat c = read(dir / "colour.jpg");
  REQUIRE(c.type() == CV_8UC3);
  const cv::Scalar mean = cv::mean(c);  // B, G, R: through YCbCr and back, within its rounding
  CHECK(mean[0] == Approx(30).margin(2));
  CHECK(mean[1] == Approx(120).margin(2));
  CHECK(mean[2] == Approx(200).margin(2));
}

TEST_CASE("a missing, empty, foreign, truncated or corrupt image file is a clear error", "[image]") {
  const fs::path dir = efio::test::scratchDir("image-bad");
  const auto path = [&](const char* name) { return (dir / name).string(); };
  CHECK_THROWS_WITH(read(dir / "none.png"), path("none.png") + ": cannot open image: No such file or directory");
  std::ofstream(dir / "empty.png").close();
  CHECK_THROWS_WITH(read(dir / "empty.png"), path("empty.png") + ": empty file, not an image");
  std::ofstream(dir / "frame.pgm") << "P5 2 2 255\n....";
  CHECK_THROWS_WITH(read(dir / "frame.pgm"), path("frame.pgm") + ": not a PNG or JPEG image");

  cv::Mat grey(40, 60, CV_8UC1);
  cv::randu(grey, 0, 256);
  writePng(dir / "cut.png", grey);
  fs::resize_file(dir / "cut.png", fs::file_size(dir / "cut.png") / 2);
  CHECK_THROWS_WITH(read(dir / "cut.png"), Catch::StartsWith(path("cut.png") + ": corrupt or truncated PNG: "));
  writePng(dir / "flipped.png", grey);
  {
    std::fstream f(dir / "flipped.png", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(60);  // inside the pixel data: its checksum no longer matches
    f.put('\x5a');
  }
  CHECK_THROWS_WITH(read(dir / "flipped.png"), Catch::StartsWith(path("flipped.png") + ": corrupt or truncated PNG: "));

  writeJpeg(dir / "cut.jpg", grey);
  fs::resize_file(dir / "cut.jpg", fs::file_size(dir / "cut.jpg") / 2);
  CHECK_THROWS_WITH(read(dir / "cut.jpg"), path("cut.jpg") + ": corrupt or truncated JPEG: Premature end of JPEG file");
  // Sound JPEGs that efio does not read: refused as such.
  writeJpeg(dir / "cmyk.jpg", cv::Mat(8, 8, CV_8UC4, cv::Scalar(10, 20, 30, 40)));
  CHECK_THROWS_WITH(read(dir / "cmyk.jpg"), path("cmyk.jpg") + ": unsupported JPEG: 4 colour components (CMYK?), expected 1 or 3");
  writeJpeg(dir / "wide.jpg", cv::Mat(8, 32769, CV_8UC1, cv::Scalar(0)));
  CHECK_THROWS_WITH(read(dir / "wide.jpg"), path("wide.jpg") + ": unsupported JPEG: 32769x8 px, more than 32768 on a side");

  CHECK_THROWS_WITH(writePng(dir / "float.png", cv::Mat(4, 4, CV_32FC1, cv::Scalar(0))),
                    path("float.png") + ": cannot write a CV_32FC1 image as PNG (8-bit grey, BGR or BGRA, or 16-bit grey)");
  CHECK_THROWS_WITH(writePng(dir / "no-such-dir" / "x.png", grey),
                    (dir / "no-such-dir" / "x.png").string() + ": cannot write image: No such file or directory");
}
