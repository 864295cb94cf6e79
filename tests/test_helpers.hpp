#pragma once
// Shared helpers for the tests: seeded random numbers and a scratch directory.
#include <filesystem>
#include <random>
#include <string>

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

/// A fresh empty directory under the system temp dir, named after the test.
inline std::filesystem::path scratchDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("efio-test-" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::string sourcePath(const std::string& relative) { return std::string(EFIO_SOURCE_DIR) + "/" + relative; }

}  // namespace efio::test
