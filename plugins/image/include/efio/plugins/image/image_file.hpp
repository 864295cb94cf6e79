#pragma once
// Image files: PNG (libpng) and JPEG (libjpeg) in, PNG out. The pixels are what OpenCV's
// cv::imread(path, IMREAD_UNCHANGED) gives, less any alpha channel: the stored values, no
// gamma applied, colour in BGR order.
#include <filesystem>
#include <string>

#include <opencv2/core/mat.hpp>

#include "efio/core/error.hpp"

namespace efio::image {

/// What read() and writePng() throw: a FileError naming the file, with the reason alone
/// for a caller that names the file its own way (an ECD folder's images.txt line).
class ImageFileError : public FileError {
 public:
  ImageFileError(const std::filesystem::path& path, const std::string& reason) : FileError(path.string(), reason), reason_(reason) {}
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::string reason_;
};

/// The image in a PNG or JPEG file (told by its first bytes, not its name): CV_8U or
/// CV_16U, one channel (grey) or three (BGR). Palette and low-bit-depth PNGs are expanded
/// to 8 bits, alpha is dropped. Throws ImageFileError naming the file and what is wrong with
/// it (missing, not an image, truncated or corrupt).
cv::Mat read(const std::filesystem::path& path);

/// Writes an 8-bit grey, BGR or BGRA image, or a 16-bit grey one, as PNG (fast
/// compression, as OpenCV's default). Throws ImageFileError when it cannot.
void writePng(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace efio::image
