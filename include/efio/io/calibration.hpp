#pragma once
// Calibration readers and writers. Three formats give the same camera::Rig:
//  - Kalibr: camchain-imucam.yaml (cam0, cam1, ...) + imu.yaml,
//  - the ze rig YAML of the original Ultimate SLAM (cameras[].camera, T_B_C) + its IMU YAML,
//  - the Event Camera Dataset calib.txt (fx fy cx cy k1 k2 p1 p2 k3; intrinsics only).
// Every invalid field is a CalibrationError naming the file and the field.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "efio/camera/rig.hpp"
#include "efio/core/error.hpp"
#include "efio/io/parse.hpp"

namespace efio::io {

namespace detail {

/// Typed, checked access to a YAML file, naming the file and field path in every error.
class YamlFile {
 public:
  explicit YamlFile(std::string path) : path_(std::move(path)) {
    std::ifstream in(path_);
    if (!in) throw FileError(path_, "cannot open file");
    try {
      root_ = YAML::Load(in);
    } catch (const YAML::Exception& e) {
      throw FileError(path_, static_cast<std::size_t>(e.mark.line + 1), "invalid YAML: " + e.msg);
    }
    if (!root_.IsMap()) throw FileError(path_, "expected a YAML map at the top level");
  }

  const std::string& path() const { return path_; }
  const YAML::Node& root() const { return root_; }

  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw CalibrationError(path_, field, what);
  }

  YAML::Node child(const YAML::Node& node, const std::string& key, const std::string& field) const {
    if (!node.IsMap() || !node[key]) fail(field, "missing");
    return node[key];
  }

  template <class T>
  T scalar(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar()) fail(field, "expected a scalar");
    try {
      return node.as<T>();
    } catch (const YAML::Exception&) {
      fail(field, "cannot read '" + node.Scalar() + "' as a number");
    }
  }

  double finite(const YAML::Node& node, const std::string& field) const {
    const double v = scalar<double>(node, field);
    if (!std::isfinite(v)) fail(field, "not a finite number");
    return v;
  }

  double nonNegative(const YAML::Node& node, const std::string& field) const {
    const double v = finite(node, field);
    if (v < 0.0) fail(field, "must not be negative (got " + node.Scalar() + ")");
    return v;
  }

  /// A flat sequence of numbers, optionally of an exact size.
  std::vector<double> numbers(const YAML::Node& node, const std::string& field, int expected = -1) const {
    if (!node.IsSequence()) fail(field, "expected a list of numbers");
    std::vector<double> values;
    for (std::size_t i = 0; i < node.size(); ++i)
      values.push_back(finite(node[i], field + "[" + std::to_string(i) + "]"));
    if (expected >= 0 && static_cast<int>(values.size()) != expected)
      fail(field, "expected " + std::to_string(expected) + " numbers, got " + std::to_string(values.size()));
    return values;
  }

 private:
  std::string path_;
  YAML::Node root_;
};

/// Checks that a 4x4 matrix is a rigid transform and converts it.
inline SE3 rigidTransform(const Eigen::Matrix4d& T, const YamlFile& file, const std::string& field) {
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const double orthogonality = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthogonality > 1e-6 || R.determinant() < 0.0)
    file.fail(field, "not a rigid transform (rotation part is not orthonormal with det +1)");
  const Eigen::RowVector4d bottom = T.row(3);
  if ((bottom - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
    file.fail(field, "not a rigid transform (last row must be 0 0 0 1)");
  return SE3(T);
}

inline camera::ImuNoise readImuNoise(const YamlFile& file, const YAML::Node& node, const std::string& prefix) {
  camera::ImuNoise noise;
  noise.acc_noise_density = file.nonNegative(file.child(node, "accelerometer_noise_density", prefix + "accelerometer_noise_density"), prefix + "accelerometer_noise_density");
  noise.acc_random_walk = file.nonNegative(file.child(node, "accelerometer_random_walk", prefix + "accelerometer_random_walk"), prefix + "accelerometer_random_walk");
  noise.gyro_noise_density = file.nonNegative(file.child(node, "gyroscope_noise_density", prefix + "gyroscope_noise_density"), prefix + "gyroscope_noise_density");
  noise.gyro_random_walk = file.nonNegative(file.child(node, "gyroscope_random_walk", prefix + "gyroscope_random_walk"), prefix + "gyroscope_random_walk");
  noise.rate_hz = file.finite(file.child(node, "update_rate", prefix + "update_rate"), prefix + "update_rate");
  if (!(noise.rate_hz > 0.0)) file.fail(prefix + "update_rate", "must be positive");
  return noise;
}

/// Reads an IMU noise file: Kalibr imu.yaml (keys under imu0) or the flat ze/Kalibr form.
inline camera::ImuNoise readImuNoiseFile(const std::string& path) {
  const YamlFile file(path);
  if (file.root()["imu0"]) return readImuNoise(file, file.root()["imu0"], "imu0.");
  return readImuNoise(file, file.root(), "");
}

inline camera::Camera makeCamera(const YamlFile& file, const std::string& field, int width, int height,
                                 const std::vector<double>& intrinsics, camera::Distortion distortion) {
  if (width <= 0 || height <= 0) file.fail(field, "image size must be positive");
  if (!(intrinsics[0] > 0.0) || !(intrinsics[1] > 0.0)) file.fail(field, "focal lengths must be positive");
  return camera::Camera(width, height, intrinsics[0], intrinsics[1], intrinsics[2], intrinsics[3], distortion);
}

inline camera::Distortion makeDistortion(const YamlFile& file, const std::string& type_field,
                                         const std::string& type, const std::string& coeff_field,
                                         const std::vector<double>& coeffs) {
  camera::Distortion d;
  auto take = [&](std::size_t min, std::size_t max) {
    if (coeffs.size() < min || coeffs.size() > max)
      file.fail(coeff_field, "expected " + std::to_string(min) + (min == max ? "" : " to " + std::to_string(max)) +
                                 " coefficients for '" + type + "', got " + std::to_string(coeffs.size()));
    for (std::size_t i = 0; i < coeffs.size(); ++i) d.k[i] = coeffs[i];
  };
  if (type == "radtan" || type == "radial-tangential") {
    d.type = camera::DistortionType::RadTan;
    take(4, 5);
  } else if (type == "equidistant") {
    d.type = camera::DistortionType::Equidistant;
    take(4, 4);
  } else if (type == "none") {
    d.type = camera::DistortionType::None;
    take(0, 0);
  } else {
    file.fail(type_field, "unknown distortion model '" + type + "' (radtan, equidistant or none)");
  }
  return d;
}

}  // namespace detail

namespace detail {

// The cameras of a Kalibr camchain-imucam.yaml, without the IMU noise.
inline camera::Rig readKalibrCameras(const std::string& camchain_path) {
  const detail::YamlFile file(camchain_path);
  camera::Rig rig;
  rig.label = camchain_path;
  for (int i = 0;; ++i) {
    const std::string key = "cam" + std::to_string(i);
    const YAML::Node cam = file.root()[key];
    if (!cam) break;
    const std::string f = key + ".";
    const std::string model = file.scalar<std::string>(file.child(cam, "camera_model", f + "camera_model"), f + "camera_model");
    if (model != "pinhole") file.fail(f + "camera_model", "unsupported camera model '" + model + "' (only pinhole)");
    const auto intrinsics = file.numbers(file.child(cam, "intrinsics", f + "intrinsics"), f + "intrinsics", 4);
    const auto resolution = file.numbers(file.child(cam, "resolution", f + "resolution"), f + "resolution", 2);
    const std::string dist_type = file.scalar<std::string>(file.child(cam, "distortion_model", f + "distortion_model"), f + "distortion_model");
    const auto coeffs = file.numbers(file.child(cam, "distortion_coeffs", f + "distortion_coeffs"), f + "distortion_coeffs");
    const auto distortion = detail::makeDistortion(file, f + "distortion_model", dist_type, f + "distortion_coeffs", coeffs);

    const YAML::Node T = file.child(cam, "T_cam_imu", f + "T_cam_imu");
    if (!T.IsSequence() || T.size() != 4) file.fail(f + "T_cam_imu", "expected a 4x4 matrix (4 rows)");
    Eigen::Matrix4d T_C_B;
    for (int r = 0; r < 4; ++r) {
      const std::string row_field = f + "T_cam_imu[" + std::to_string(r) + "]";
      const auto row = file.numbers(T[r], row_field);
      if (row.size() != 4) file.fail(row_field, "expected a 4x4 matrix (4 numbers per row), got " + std::to_string(row.size()));
      for (int c = 0; c < 4; ++c) T_C_B(r, c) = row[c];
    }
    camera::CameraSensor sensor;
    sensor.label = key;
    sensor.camera = detail::makeCamera(file, f + "resolution", static_cast<int>(resolution[0]),
                                       static_cast<int>(resolution[1]), intrinsics, distortion);
    sensor.T_B_C = detail::rigidTransform(T_C_B, file, f + "T_cam_imu").inverse();
    if (i == 0 && cam["timeshift_cam_imu"])
      rig.time_offset_cam_imu = secondsToNs(file.finite(cam["timeshift_cam_imu"], f + "timeshift_cam_imu"));
    rig.cameras.push_back(std::move(sensor));
  }
  if (rig.cameras.empty()) file.fail("cam0", "missing (no camera in the file)");
  return rig;
}

// The cameras of a ze rig YAML, without the IMU noise.
inline camera::Rig readZeCameras(const std::string& rig_path) {
  const detail::YamlFile file(rig_path);
  camera::Rig rig;
  rig.label = file.root()["label"] ? file.scalar<std::string>(file.root()["label"], "label") : rig_path;
  const YAML::Node cameras = file.child(file.root(), "cameras", "cameras");
  if (!cameras.IsSequence() || cameras.size() == 0) file.fail("cameras", "expected a non-empty list");
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    const std::string f = "cameras[" + std::to_string(i) + "].";
    const YAML::Node cam = file.child(cameras[i], "camera", f + "camera");
    const std::string c = f + "camera.";
    auto matrix = [&](const YAML::Node& node, const std::string& field, int rows, int cols) {
      const int file_rows = file.scalar<int>(file.child(node, "rows", field + ".rows"), field + ".rows");
      const int file_cols = file.scalar<int>(file.child(node, "cols", field + ".cols"), field + ".cols");
      const auto data = file.numbers(file.child(node, "data", field + ".data"), field + ".data");
      if (file_rows != rows || file_cols != cols)
        file.fail(field, "expected a " + std::to_string(rows) + "x" + std::to_string(cols) + " matrix, got " +
                             std::to_string(file_rows) + "x" + std::to_string(file_cols));
      if (static_cast<int>(data.size()) != rows * cols)
        file.fail(field + ".data", "expected " + std::to_string(rows * cols) + " numbers for a " + std::to_string(rows) +
                                       "x" + std::to_string(cols) + " matrix, got " + std::to_string(data.size()));
      return data;
    };
    const std::string type = file.scalar<std::string>(file.child(cam, "type", c + "type"), c + "type");
    if (type != "pinhole") file.fail(c + "type", "unsupported camera type '" + type + "' (only pinhole)");
    const int width = file.scalar<int>(file.child(cam, "image_width", c + "image_width"), c + "image_width");
    const int height = file.scalar<int>(file.child(cam, "image_height", c + "image_height"), c + "image_height");
    const auto intrinsics = matrix(file.child(cam, "intrinsics", c + "intrinsics"), c + "intrinsics", 4, 1);
    const YAML::Node dist = file.child(cam, "distortion", c + "distortion");
    const std::string dist_type = file.scalar<std::string>(file.child(dist, "type", c + "distortion.type"), c + "distortion.type");
    std::vector<double> coeffs;
    if (dist_type != "none") {
      const YAML::Node params = file.child(dist, "parameters", c + "distortion.parameters");
      const int n = file.scalar<int>(file.child(params, "rows", c + "distortion.parameters.rows"), c + "distortion.parameters.rows");
      coeffs = matrix(params, c + "distortion.parameters", n, 1);
    }
    const auto distortion = detail::makeDistortion(file, c + "distortion.type", dist_type, c + "distortion.parameters", coeffs);
    const auto t = matrix(file.child(cameras[i], "T_B_C", f + "T_B_C"), f + "T_B_C", 4, 4);
    const Eigen::Matrix4d T_B_C = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(t.data());

    camera::CameraSensor sensor;
    sensor.label = cam["label"] ? file.scalar<std::string>(cam["label"], c + "label") : "cam" + std::to_string(i);
    sensor.camera = detail::makeCamera(file, c + "intrinsics", width, height, intrinsics, distortion);
    sensor.T_B_C = detail::rigidTransform(T_B_C, file, f + "T_B_C");
    rig.cameras.push_back(std::move(sensor));
  }
  return rig;
}

}  // namespace detail

/// Reads a Kalibr camera–IMU calibration (camchain-imucam.yaml) and IMU noise (imu.yaml).
/// T_B_C is the inverse of Kalibr's T_cam_imu; the time offset is cam0's timeshift_cam_imu.
inline camera::Rig readKalibrRig(const std::string& camchain_path, const std::string& imu_path) {
  auto rig = detail::readKalibrCameras(camchain_path);
  rig.imu = detail::readImuNoiseFile(imu_path);
  return rig;
}

/// Reads the ze rig YAML of the original Ultimate SLAM (e.g. DAVIS-IJRR17.yaml) and its IMU
/// noise YAML (e.g. davis_mpu6150.yaml). The ze format carries no camera–IMU time offset.
inline camera::Rig readZeRig(const std::string& rig_path, const std::string& imu_path) {
  auto rig = detail::readZeCameras(rig_path);
  rig.imu = detail::readImuNoiseFile(imu_path);
  return rig;
}

/// Reads an ECD calib.txt: one line `fx fy cx cy k1 k2 p1 p2 [k3]`. The file has no image
/// size (pass the sensor's, DAVIS240 by default), no extrinsics (identity, with a warning)
/// and no IMU noise (efio's defaults, with a warning).
inline camera::Rig readEcdCalib(const std::string& path, int width = 240, int height = 180) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot open file");
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") != std::string::npos) break;
  }
  double v[9] = {};
  const int n = parseDoubles(line, v, 9);
  if (n != 8 && n != 9)
    throw FileError(path, line_no == 0 ? 1 : line_no,
                    "expected 'fx fy cx cy k1 k2 p1 p2 [k3]' (8 or 9 numbers)");
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) throw FileError(path, line_no, "non-finite number in calibration");
  if (!(v[0] > 0.0) || !(v[1] > 0.0)) throw FileError(path, line_no, "focal lengths must be positive");
  camera::Distortion d;
  d.type = camera::DistortionType::RadTan;
  for (int i = 0; i < 5; ++i) d.k[i] = v[4 + i];  // v[8] is 0 when k3 is absent
  camera::Rig rig;
  rig.label = path;
  rig.cameras.push_back({"cam0", camera::Camera(width, height, v[0], v[1], v[2], v[3], d), SE3()});
  rig.warnings.push_back(path + ": calib.txt has no camera-IMU extrinsics; using identity T_B_C");
  rig.warnings.push_back(path + ": calib.txt has no IMU noise; using efio's default noise model");
  return rig;
}

/// Writes a rig as Kalibr camchain-imucam.yaml and imu.yaml (full double precision).
inline void writeKalibrRig(const std::string& camchain_path, const std::string& imu_path, const camera::Rig& rig) {
  std::ofstream cam(camchain_path);
  if (!cam) throw FileError(camchain_path, "cannot write file");
  cam << std::setprecision(17);
  for (std::size_t i = 0; i < rig.cameras.size(); ++i) {
    const auto& s = rig.cameras[i];
    const auto& c = s.camera;
    const Eigen::Matrix4d T = s.T_B_C.inverse().matrix();
    cam << "cam" << i << ":\n  T_cam_imu:\n";
    for (int r = 0; r < 4; ++r)
      cam << "  - [" << T(r, 0) << ", " << T(r, 1) << ", " << T(r, 2) << ", " << T(r, 3) << "]\n";
    cam << "  camera_model: pinhole\n";
    const auto& d = c.distortion();
    const int ncoeffs = d.type == camera::DistortionType::None ? 0 : (d.type == camera::DistortionType::RadTan && d.k[4] != 0.0 ? 5 : 4);
    cam << "  distortion_coeffs: [";
    for (int k = 0; k < ncoeffs; ++k) cam << (k ? ", " : "") << d.k[k];
    cam << "]\n  distortion_model: " << camera::toString(d.type) << "\n";
    cam << "  intrinsics: [" << c.fx() << ", " << c.fy() << ", " << c.cx() << ", " << c.cy() << "]\n";
    cam << "  resolution: [" << c.width() << ", " << c.height() << "]\n";
    cam << "  timeshift_cam_imu: " << nsToSeconds(rig.time_offset_cam_imu) << "\n";
  }
  if (!cam) throw FileError(camchain_path, "write failed");

  std::ofstream imu(imu_path);
  if (!imu) throw FileError(imu_path, "cannot write file");
  imu << std::setprecision(17) << "imu0:\n"
      << "  accelerometer_noise_density: " << rig.imu.acc_noise_density << "\n"
      << "  accelerometer_random_walk: " << rig.imu.acc_random_walk << "\n"
      << "  gyroscope_noise_density: " << rig.imu.gyro_noise_density << "\n"
      << "  gyroscope_random_walk: " << rig.imu.gyro_random_walk << "\n"
      << "  update_rate: " << rig.imu.rate_hz << "\n";
  if (!imu) throw FileError(imu_path, "write failed");
}

/// Writes an ECD calib.txt for a radtan (or undistorted) camera.
inline void writeEcdCalib(const std::string& path, const camera::Camera& c) {
  if (c.distortion().type == camera::DistortionType::Equidistant)
    throw ConfigError("calib.txt holds radtan distortion only; cannot write an equidistant camera to " + path);
  std::ofstream out(path);
  if (!out) throw FileError(path, "cannot write file");
  const auto& k = c.distortion().k;
  out << std::setprecision(17) << c.fx() << ' ' << c.fy() << ' ' << c.cx() << ' ' << c.cy() << ' ' << k[0] << ' '
      << k[1] << ' ' << k[2] << ' ' << k[3] << ' ' << k[4] << '\n';
  if (!out) throw FileError(path, "write failed");
}

/// Reads any of the three formats, told apart by content: a YAML map with `cam0` is Kalibr,
/// one with `cameras` is ze, anything else is tried as an ECD calib.txt. The IMU noise comes
/// from `imu_path`, else from `imu.yaml` beside a Kalibr file, else efio's defaults (with a
/// warning). A calib.txt holds no image size: `ecd_size` gives it (the sensor's, when the
/// data says; the DAVIS 240C's by default).
inline camera::Rig readRig(const std::string& calib_path, const std::optional<std::string>& imu_path = {},
                           std::pair<int, int> ecd_size = {240, 180}) {
  namespace fs = std::filesystem;
  if (!fs::exists(calib_path)) throw FileError(calib_path, "cannot open file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(calib_path);
  } catch (const YAML::Exception&) {
    // not YAML: an ECD calib.txt
  }
  const bool kalibr = root.IsMap() && root["cam0"];
  const bool ze = root.IsMap() && root["cameras"];
  if (!kalibr && !ze) {
    auto rig = readEcdCalib(calib_path, ecd_size.first, ecd_size.second);
    if (imu_path) {
      rig.imu = detail::readImuNoiseFile(*imu_path);
      rig.warnings.pop_back();  // the noise now comes from a file
    }
    return rig;
  }
  auto rig = kalibr ? detail::readKalibrCameras(calib_path) : detail::readZeCameras(calib_path);
  const auto beside = fs::path(calib_path).parent_path() / "imu.yaml";
  if (imu_path) {
    rig.imu = detail::readImuNoiseFile(*imu_path);
  } else if (kalibr && fs::exists(beside)) {
    rig.imu = detail::readImuNoiseFile(beside.string());
  } else {
    rig.warnings.push_back(calib_path + ": no IMU noise file given; using efio's default noise model");
  }
  return rig;
}

}  // namespace efio::io
