#pragma once
// Reads a text file line by line through a fixed buffer: bounded memory for files of any
// size, and the line number of every line for error messages.
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "efio/core/error.hpp"

namespace efio::ecd {

class LineReader {
 public:
  static constexpr std::size_t kDefaultBuffer = std::size_t{1} << 20;

  explicit LineReader(std::string path, std::size_t buffer_size = kDefaultBuffer)
      : path_(std::move(path)), buffer_(buffer_size) {
    file_.reset(std::fopen(path_.c_str(), "rb"));
    if (!file_) throw FileError(path_, "cannot open file");
  }

  const std::string& path() const { return path_; }
  /// 1-based number of the line last returned.
  std::size_t lineNumber() const { return line_; }

  /// The next line without its '\n' (and '\r'); false at the end of the file.
  bool next(std::string_view& line) {
    for (;;) {
      const char* begin = buffer_.data() + pos_;
      const void* nl = std::memchr(begin, '\n', end_ - pos_);
      if (nl) {
        const std::size_t len = static_cast<std::size_t>(static_cast<const char*>(nl) - begin);
        line = trimCr(std::string_view(begin, len));
        pos_ += len + 1;
        ++line_;
        return true;
      }
      if (eof_) {
        if (pos_ == end_) return false;
        line = trimCr(std::string_view(begin, end_ - pos_));  // last line without '\n'
        pos_ = end_;
        ++line_;
        return true;
      }
      refill();
    }
  }

  /// The bytes read ahead and not yet returned, for a caller that parses lines where they
  /// lie (parseEventInBuffer); skip() then marks the `bytes` of one whole line as read.
  std::string_view pending() const { return {buffer_.data() + pos_, end_ - pos_}; }
  void skip(std::size_t bytes) {
    pos_ += bytes;
    ++line_;
  }

 private:
  struct Closer {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };

  static std::string_view trimCr(std::string_view s) {
    return !s.empty() && s.back() == '\r' ? s.substr(0, s.size() - 1) : s;
  }

  void refill() {
    const std::size_t rest = end_ - pos_;
    if (rest == buffer_.size())
      throw FileError(path_, line_ + 1, "line longer than " + std::to_string(buffer_.size()) + " bytes");
    std::memmove(buffer_.data(), buffer_.data() + pos_, rest);
    pos_ = 0;
    end_ = rest;
    const std::size_t got = std::fread(buffer_.data() + end_, 1, buffer_.size() - end_, file_.get());
    if (got == 0) {
      if (std::ferror(file_.get())) throw FileError(path_, "read error");
      eof_ = true;
    }
    end_ += got;
  }

  std::string path_;
  std::unique_ptr<std::FILE, Closer> file_;
  std::vector<char> buffer_;
  std::size_t pos_ = 0, end_ = 0, line_ = 0;
  bool eof_ = false;
};

}  // namespace efio::ecd
