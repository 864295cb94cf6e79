#include "efio/plugins/image/image_file.hpp"

#include <bit>
#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <jpeglib.h>  // after <cstdio>: it uses FILE without including it
#include <png.h>
#include <zlib.h>

#include <opencv2/imgproc.hpp>

namespace efio::image {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

File open(const std::filesystem::path& path, const char* mode, const char* what) {
  File f(std::fopen(path.c_str(), mode));
  if (!f) throw ImageFileError(path, std::string(what) + ": " + std::strerror(errno));
  return f;
}

constexpr bool kLittleEndian = std::endian::native == std::endian::little;
constexpr png_uint_32 kMaxSide = 1 << 15;  // px; a corrupt header's size is refused, not allocated

// libpng and libjpeg report an error by a longjmp back to the setjmp of the function that
// called them. Everything with a destructor in that function is made before its setjmp,
// so the jump skips no destructor (the C++ rule for setjmp); the message is kept in a
// plain buffer the libraries write through a pointer.
struct Failure {
  char message[JMSG_LENGTH_MAX > 256 ? JMSG_LENGTH_MAX : 256] = {};
};

[[noreturn]] void pngError(png_structp png, png_const_charp message) {
  auto* failure = static_cast<Failure*>(png_get_error_ptr(png));
  std::snprintf(failure->message, sizeof failure->message, "%s", message);
  png_longjmp(png, 1);
}
void pngWarning(png_structp, png_const_charp) {}  // an unknown or misplaced chunk: the pixels are fine

cv::Mat readPng(const std::filesystem::path& path, std::FILE* file) {
  Failure failure;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &failure, pngError, pngWarning);
  if (!png) throw ImageFileError(path, "out of memory reading PNG");
  png_infop info = png_create_info_struct(png);
  cv::Mat image;
  std::vector<png_bytep> rows;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw ImageFileError(path, std::string("corrupt or truncated PNG: ") + failure.message);
  }
  if (!info) png_error(png, "out of memory");
  png_set_user_limits(png, kMaxSide, kMaxSide);
  png_init_io(png, file);
  png_read_info(png, info);
  const int type = png_get_color_type(png, info);
  if (type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (type == PNG_COLOR_TYPE_GRAY && png_get_bit_depth(png, info) < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (png_get_bit_depth(png, info) == 16 && kLittleEndian) png_set_swap(png);  // PNG stores big-endian
  png_set_strip_alpha(png);
  png_set_bgr(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  const int channels = png_get_channels(png, info);
  if (channels != 1 && channels != 3) png_error(png, "unexpected channel count after expansion");
  image.create(static_cast<int>(png_get_image_height(png, info)), static_cast<int>(png_get_image_width(png, info)),
               CV_MAKETYPE(png_get_bit_depth(png, info) == 16 ? CV_16U : CV_8U, channels));
  rows.resize(static_cast<std::size_t>(image.rows));
  for (int r = 0; r < image.rows; ++r) rows[static_cast<std::size_t>(r)] = image.ptr(r);
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return image;
}

struct JpegFailure {
  jpeg_error_mgr manager;  // first: libjpeg's error pointer is to it
  std::jmp_buf jump;
  Failure failure;
};

[[noreturn]] void jpegError(j_common_ptr jpeg) {
  auto* f = reinterpret_cast<JpegFailure*>(jpeg->err);
  (*jpeg->err->format_message)(jpeg, f->failure.message);
  std::longjmp(f->jump, 1);
}
// A warning (level −1) is an error here: libjpeg warns of a file that ends early and then
// makes up the missing rows, which would be silently wrong pixels. Traces are ignored.
void jpegMessage(j_common_ptr jpeg, int level) {
  if (level < 0) jpegError(jpeg);
}

cv::Mat readJpeg(const std::filesystem::path& path, std::FILE* file) {
  jpeg_decompress_struct jpeg{};
  JpegFailure error{};
  cv::Mat image;
  jpeg.err = jpeg_std_error(&error.manager);
  error.manager.error_exit = jpegError;
  error.manager.emit_message = jpegMessage;
  if (setjmp(error.jump)) {
    jpeg_destroy_decompress(&jpeg);
    throw ImageFileError(path, std::string("corrupt or truncated JPEG: ") + error.failure.message);
  }
  jpeg_create_decompress(&jpeg);
  jpeg_stdio_src(&jpeg, file);
  jpeg_read_header(&jpeg, TRUE);
  // A sound file efio does not read is refused as such, not as a corrupt one.
  const auto refuse = [&](const std::string& why) {
    jpeg_destroy_decompress(&jpeg);
    throw ImageFileError(path, "unsupported JPEG: " + why);
  };
  if (jpeg.num_components == 1) {
    jpeg.out_color_space = JCS_GRAYSCALE;
  } else if (jpeg.num_components == 3) {
    jpeg.out_color_space = JCS_RGB;  // swapped to BGR below, as OpenCV gives it
  } else {
    refuse(std::to_string(jpeg.num_components) + " colour components (CMYK?), expected 1 or 3");
  }
  if (jpeg.image_width > kMaxSide || jpeg.image_height > kMaxSide)
    refuse(std::to_string(jpeg.image_width) + "x" + std::to_string(jpeg.image_height) + " px, more than " + std::to_string(kMaxSide) +
           " on a side");
  jpeg_start_decompress(&jpeg);
  image.create(static_cast<int>(jpeg.output_height), static_cast<int>(jpeg.output_width), CV_8UC(jpeg.output_components));
  while (jpeg.output_scanline < jpeg.output_height) {
    JSAMPROW row = image.ptr(static_cast<int>(jpeg.output_scanline));
    jpeg_read_scanlines(&jpeg, &row, 1);
  }
  jpeg_finish_decompress(&jpeg);
  jpeg_destroy_decompress(&jpeg);
  if (image.channels() == 3) cv::cvtColor(image, image, cv::COLOR_RGB2BGR);
  return image;
}

}  // namespace

cv::Mat read(const std::filesystem::path& path) {
  const File file = open(path, "rb", "cannot open image");
  unsigned char head[8] = {};
  const std::size_t n = std::fread(head, 1, sizeof head, file.get());
  std::rewind(file.get());
  if (n == sizeof head && png_sig_cmp(head, 0, sizeof head) == 0) return readPng(path, file.get());
  if (n >= 3 && head[0] == 0xFF && head[1] == 0xD8 && head[2] == 0xFF) return readJpeg(path, file.get());
  throw ImageFileError(path, n == 0 ? "empty file, not an image" : "not a PNG or JPEG image");
}

void writePng(const std::filesystem::path& path, const cv::Mat& image) {
  const int type = image.type();
  if (type != CV_8UC1 && type != CV_8UC3 && type != CV_8UC4 && type != CV_16UC1)
    throw ImageFileError(path, "cannot write a " + cv::typeToString(type) + " image as PNG (8-bit grey, BGR or BGRA, or 16-bit grey)");
  if (image.empty()) throw ImageFileError(path, "cannot write an empty image");
  File file = open(path, "wb", "cannot write image");
  Failure failure;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &failure, pngError, pngWarning);
  if (!png) throw ImageFileError(path, "out of memory writing PNG");
  png_infop info = png_create_info_struct(png);
  std::vector<png_bytep> rows(static_cast<std::size_t>(image.rows));
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw ImageFileError(path, std::string("cannot write PNG: ") + failure.message);
  }
  if (!info) png_error(png, "out of memory");
  png_init_io(png, file.get());
  // OpenCV's default: the Sub filter, zlib's fastest level and run-length strategy.
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
  png_set_compression_level(png, Z_BEST_SPEED);
  png_set_compression_strategy(png, Z_RLE);
  const int channels = image.channels();
  const int color = channels == 1 ? PNG_COLOR_TYPE_GRAY : channels == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_RGB_ALPHA;
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.cols), static_cast<png_uint_32>(image.rows), image.depth() == CV_16U ? 16 : 8,
               color, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  if (channels > 1) png_set_bgr(png);
  if (image.depth() == CV_16U && kLittleEndian) png_set_swap(png);
  for (int r = 0; r < image.rows; ++r) rows[static_cast<std::size_t>(r)] = const_cast<png_bytep>(image.ptr(r));
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fclose(file.release()) != 0) throw ImageFileError(path, std::string("cannot write image: ") + std::strerror(errno));
}

}  // namespace efio::image
