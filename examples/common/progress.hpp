#pragma once
// A progress bar on a terminal, plain lines (every 10 %) otherwise.
#include <chrono>
#include <cstdio>
#include <string>

#include <unistd.h>

namespace efio::examples {

class Progress {
 public:
  Progress(std::string label, double total) : label_(std::move(label)), total_(total), tty_(isatty(fileno(stderr)) != 0) {}

  /// Reports `done` of `total`, with a free-form suffix (rates, counts).
  void update(double done, const std::string& suffix = "") {
    const double f = total_ > 0 ? std::min(1.0, done / total_) : 1.0;
    if (tty_) {
      const auto now = std::chrono::steady_clock::now();
      if (f < 1.0 && now - last_ < std::chrono::milliseconds(100)) return;
      last_ = now;
      const int width = 30, filled = static_cast<int>(f * width);
      std::fprintf(stderr, "\r%s [%s%s] %3.0f%% %s\033[K", label_.c_str(), std::string(static_cast<std::size_t>(filled), '#').c_str(),
                   std::string(static_cast<std::size_t>(width - filled), ' ').c_str(), 100 * f, suffix.c_str());
    } else {
      const int decile = static_cast<int>(f * 10);
      if (decile <= last_decile_) return;
      last_decile_ = decile;
      std::fprintf(stderr, "%s: %3d%% %s\n", label_.c_str(), decile * 10, suffix.c_str());
    }
  }
  void finish(const std::string& suffix = "") {
    update(total_, suffix);
    if (tty_) std::fputc('\n', stderr);
  }

 private:
  std::string label_;
  double total_;
  bool tty_;
  int last_decile_ = -1;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace efio::examples
