#pragma once
// Trajectory files: one pose per line, `t px py pz qx qy qz qw` (t in seconds with nine
// decimals) — the ECD groundtruth.txt, TUM and evo format. Lines starting with '#' are
// comments.
#include <cmath>
#include <fstream>
#include <iomanip>
#include <string>
#include <vector>

#include "efio/core/error.hpp"
#include "efio/core/se3.hpp"
#include "efio/core/stamped_pose.hpp"
#include "efio/core/time.hpp"
#include "efio/io/parse.hpp"

namespace efio::io {

using efio::StampedPose;
using efio::Trajectory;

inline void writeTrajectory(const std::string& path, const Trajectory& trajectory,
                            const std::string& header = "t px py pz qx qy qz qw") {
  std::ofstream out(path);
  if (!out) throw FileError(path, "cannot write file");
  if (!header.empty()) out << "# " << header << '\n';
  out << std::setprecision(9) << std::fixed;
  for (const auto& s : trajectory) {
    const auto& p = s.pose.translation();
    const auto& q = s.pose.quaternion();
    out << formatSeconds(s.t) << ' ' << p.x() << ' ' << p.y() << ' ' << p.z() << ' ' << q.x() << ' ' << q.y()
        << ' ' << q.z() << ' ' << q.w() << '\n';
  }
  if (!out) throw FileError(path, "write failed");
}

/// Reads a trajectory; every malformed line, non-unit quaternion or timestamp going
/// backwards is a FileError with the line number.
inline Trajectory readTrajectory(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot open file");
  Trajectory trajectory;
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const char* p = skipBlanks(line.data(), line.data() + line.size());
    const char* last = line.data() + line.size();
    if (p == last || *p == '#' || *p == '\r') continue;
    StampedPose s;
    const char* end = parseSeconds(p, last, s.t);
    if (!end) throw FileError(path, line_no, "expected a timestamp in seconds");
    double v[7];
    if (parseDoubles(std::string_view(end, static_cast<std::size_t>(last - end)), v, 7) != 7)
      throw FileError(path, line_no, "expected 8 numbers: t px py pz qx qy qz qw");
    for (double x : v)
      if (!std::isfinite(x)) throw FileError(path, line_no, "non-finite number");
    const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    if (std::abs(q.norm() - 1.0) > 1e-3) throw FileError(path, line_no, "quaternion is not of unit norm");
    if (!trajectory.empty() && s.t <= trajectory.back().t)
      throw FileError(path, line_no, "timestamp not after the previous line's");
    s.pose = SE3(q, Eigen::Vector3d(v[0], v[1], v[2]));
    trajectory.push_back(s);
  }
  return trajectory;
}

}  // namespace efio::io
