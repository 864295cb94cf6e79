#pragma once
// Shared helpers for the tests: seeded random numbers and a scratch directory.
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include <Eigen/Core>

namespace efio::test {

/// A deterministic generator per test, so failures reproduce.
inline std::mt19937_64& rng() {
  static std::mt19937_64 generator(20180401);
  return generator;
}

inline Eigen::Vector3d randomVector(double scale = 1.0) {
  std::normal_distribution<double> n(0.0, scale);
  return {n(rng()), n(rng()), n(rng())};
}

inline double uniform(double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng());
}

/// A fresh empty directory under the system temp dir, named after the test and the process
/// (ctest runs test cases in parallel processes).
inline std::filesystem::path scratchDir(const std::string& name) {
  // Removed when the test program exits.
  struct Cleanup {
    std::vector<std::filesystem::path> dirs;
    ~Cleanup() {
      std::error_code ec;
      for (const auto& d : dirs) std::filesystem::remove_all(d, ec);
    }
  };
  static Cleanup cleanup;
  const auto dir = std::filesystem::temp_directory_path() / ("efio-test-" + name + "-" + std::to_string(::getpid()));
  cleanup.dirs.push_back(dir);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::string sourcePath(const std::string& relative) { return std::string(EFIO_SOURCE_DIR) + "/" + relative; }

}  // namespace efio::test
