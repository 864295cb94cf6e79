#pragma once
// Pinhole camera with radial-tangential (Kalibr "radtan", ECD calib.txt, OpenCV k1 k2 p1 p2
// k3) or equidistant (Kalibr "equidistant", OpenCV fisheye k1..k4) distortion.
// Points are in the camera frame C (z forward); pixels are (u, v) = (column, row) with the
// centre of the top-left pixel at (0, 0).
#include <array>
#include <cmath>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "efio/core/error.hpp"

namespace efio::camera {

enum class DistortionType { None, RadTan, Equidistant };

inline std::string toString(DistortionType type) {
  switch (type) {
    case DistortionType::None: return "none";
    case DistortionType::RadTan: return "radtan";
    case DistortionType::Equidistant: return "equidistant";
  }
  return "unknown";
}

struct Distortion;

/// The distortion of a normalised point, for any scalar type (double, ceres::Jet).
template <class T>
void distortPoint(const Distortion& d, const T& x, const T& y, T& xd, T& yd);

struct Distortion {
  DistortionType type = DistortionType::None;
  std::array<double, 5> k{};

  /// Distorts a point of the normalised image plane; optionally returns d(distorted)/d(x).
  Eigen::Vector2d apply(const Eigen::Vector2d& x, Eigen::Matrix2d* J = nullptr) const {
    switch (type) {
      case DistortionType::None:
        if (J) J->setIdentity();
        return x;
      case DistortionType::RadTan: return applyRadTan(x, J);
      case DistortionType::Equidistant: return applyEquidistant(x, J);
    }
    if (J) J->setIdentity();
    return x;
  }

 private:
  Eigen::Vector2d applyRadTan(const Eigen::Vector2d& p, Eigen::Matrix2d* J) const {
    const double k1 = k[0], k2 = k[1], p1 = k[2], p2 = k[3], k3 = k[4];
    const double x = p.x(), y = p.y();
    const double xx = x * x, yy = y * y, xy = x * y, r2 = xx + yy;
    const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    Eigen::Vector2d out;
    distortPoint(*this, x, y, out.x(), out.y());
    if (J) {
      const double dradial_dr2 = k1 + r2 * (2.0 * k2 + 3.0 * r2 * k3);
      (*J)(0, 0) = radial + 2.0 * xx * dradial_dr2 + 2.0 * p1 * y + 6.0 * p2 * x;
      (*J)(0, 1) = 2.0 * xy * dradial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y;
      (*J)(1, 0) = 2.0 * xy * dradial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y;
      (*J)(1, 1) = radial + 2.0 * yy * dradial_dr2 + 6.0 * p1 * y + 2.0 * p2 * x;
    }
    return out;
  }

  Eigen::Vector2d applyEquidistant(const Eigen::Vector2d& p, Eigen::Matrix2d* J) const {
    const double r = p.norm();
    if (r < 1e-9) {  // θd/r -> 1 at the centre
      if (J) J->setIdentity();
      return p;
    }
    const double theta = std::atan(r);
    const double t2 = theta * theta;
    const double poly = 1.0 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3])));
    const double theta_d = theta * poly;
    const double s = theta_d / r;
    Eigen::Vector2d out;
    distortPoint(*this, p.x(), p.y(), out.x(), out.y());
    if (J) {
      const double dpoly_dtheta = theta * (2.0 * k[0] + t2 * (4.0 * k[1] + t2 * (6.0 * k[2] + t2 * 8.0 * k[3])));
      const double dthetad_dr = (poly + theta * dpoly_dtheta) / (1.0 + r * r);
      const double ds_dr = (dthetad_dr - s) / r;
      const Eigen::Vector2d dr_dp = p / r;
      *J = s * Eigen::Matrix2d::Identity() + ds_dr * p * dr_dp.transpose();
    }
    return out;
  }
};

template <class T>
void distortPoint(const Distortion& d, const T& x, const T& y, T& xd, T& yd) {
  using std::atan;
  using std::sqrt;
  const auto& k = d.k;
  switch (d.type) {
    case DistortionType::RadTan: {
      const T xx = x * x, yy = y * y, xy = x * y, r2 = xx + yy;
      const T radial = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
      xd = x * radial + 2.0 * k[2] * xy + k[3] * (r2 + 2.0 * xx);
      yd = y * radial + k[2] * (r2 + 2.0 * yy) + 2.0 * k[3] * xy;
      return;
    }
    case DistortionType::Equidistant: {
      const T r2 = x * x + y * y;
      if (r2 < T(1e-18)) {  // θd/r -> 1 at the centre
        xd = x;
        yd = y;
        return;
      }
      const T r = sqrt(r2);
      const T theta = atan(r), t2 = theta * theta;
      const T s = theta * (1.0 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3])))) / r;
      xd = s * x;
      yd = s * y;
      return;
    }
    case DistortionType::None: break;
  }
  xd = x;
  yd = y;
}

/// A calibrated camera: image size, pinhole intrinsics and a distortion model.
class Camera {
 public:
  Camera() = default;
  Camera(int width, int height, double fx, double fy, double cx, double cy, Distortion distortion = {})
      : width_(width), height_(height), fx_(fx), fy_(fy), cx_(cx), cy_(cy), distortion_(distortion) {
    if (width <= 0 || height <= 0) throw ConfigError("Camera: image size must be positive");
    if (!(fx > 0.0) || !(fy > 0.0)) throw ConfigError("Camera: focal lengths must be positive");
  }

  int width() const { return width_; }
  int height() const { return height_; }
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  const Distortion& distortion() const { return distortion_; }

  /// Pixel of a point on the normalised image plane (z = 1), with distortion.
  Eigen::Vector2d projectNormalized(const Eigen::Vector2d& xn, Eigen::Matrix2d* J = nullptr) const {
    const Eigen::Vector2d xd = distortion_.apply(xn, J);
    if (J) {
      J->row(0) *= fx_;
      J->row(1) *= fy_;
    }
    return {fx_ * xd.x() + cx_, fy_ * xd.y() + cy_};
  }

  /// Pixel of a 3D point in the camera frame; nullopt when the point is not in front of the
  /// camera. `J` receives d(pixel)/d(p_C).
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_C,
                                         Eigen::Matrix<double, 2, 3>* J = nullptr) const {
    if (!(p_C.z() > kMinDepth)) return std::nullopt;
    const double inv_z = 1.0 / p_C.z();
    const Eigen::Vector2d xn(p_C.x() * inv_z, p_C.y() * inv_z);
    if (!J) return projectNormalized(xn);
    Eigen::Matrix2d Jd = Eigen::Matrix2d::Zero();
    const Eigen::Vector2d px = projectNormalized(xn, &Jd);
    Eigen::Matrix<double, 2, 3> Jn;  // d(xn)/d(p_C)
    Jn << inv_z, 0.0, -xn.x() * inv_z, 0.0, inv_z, -xn.y() * inv_z;
    *J = Jd * Jn;
    return px;
  }

  /// Point on the normalised image plane (z = 1) seen at a pixel: inverts the distortion by
  /// Gauss-Newton iterations started at the distorted point.
  Eigen::Vector2d undistortToNormalized(const Eigen::Vector2d& px) const {
    const Eigen::Vector2d xd((px.x() - cx_) / fx_, (px.y() - cy_) / fy_);
    if (distortion_.type == DistortionType::None) return xd;
    Eigen::Vector2d x = xd;
    for (int i = 0; i < kMaxUndistortIterations; ++i) {
      Eigen::Matrix2d J;
      const Eigen::Vector2d r = distortion_.apply(x, &J) - xd;
      if (r.squaredNorm() < 1e-26) break;
      const double det = J(0, 0) * J(1, 1) - J(0, 1) * J(1, 0);  // 2x2 solve by Cramer's rule
      if (std::abs(det) < 1e-12) break;
      x.x() -= (J(1, 1) * r.x() - J(0, 1) * r.y()) / det;
      x.y() -= (J(0, 0) * r.y() - J(1, 0) * r.x()) / det;
    }
    return x;
  }

  /// Bearing (z = 1 scaling) of the ray through a pixel.
  Eigen::Vector3d backProject(const Eigen::Vector2d& px) const {
    const Eigen::Vector2d xn = undistortToNormalized(px);
    return {xn.x(), xn.y(), 1.0};
  }

  /// True when the pixel lies inside the image, at least `margin` pixels from the border.
  bool isInside(const Eigen::Vector2d& px, double margin = 0.0) const {
    return px.x() >= margin && px.y() >= margin && px.x() <= width_ - 1 - margin &&
           px.y() <= height_ - 1 - margin;
  }

 private:
  static constexpr double kMinDepth = 1e-6;
  static constexpr int kMaxUndistortIterations = 30;

  int width_ = 0;
  int height_ = 0;
  double fx_ = 1.0, fy_ = 1.0, cx_ = 0.0, cy_ = 0.0;
  Distortion distortion_;
};

}  // namespace efio::camera
