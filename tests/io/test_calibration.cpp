#include <catch2/catch.hpp>

#include <fstream>

#include "efio/io/calibration.hpp"
#include "../test_helpers.hpp"

using efio::camera::DistortionType;
using efio::io::readEcdCalib;
using efio::io::readKalibrRig;
using efio::io::readZeRig;

namespace {

const std::string kZeRig = efio::test::sourcePath("config/davis-ijrr17/DAVIS-IJRR17.yaml");
const std::string kZeImu = efio::test::sourcePath("config/davis-ijrr17/davis_mpu6150.yaml");

std::string writeFile(const std::filesystem::path& dir, const std::string& name, const std::string& text) {
  const auto path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

const char* kKalibrCamchain = R"(cam0:
  T_cam_imu:
  - [0.9999, -0.0122, 0.0063, 0.0067]
  - [0.0122, 0.9999, 0.0094, 0.0007]
  - [-0.0064, -0.0093, 0.9999, 0.0343]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: pinhole
  distortion_coeffs: [-0.38, 0.19, -0.001, -0.0006]
  distortion_model: radtan
  intrinsics: [199.4, 199.7, 133.8, 114.0]
  resolution: [240, 180]
  timeshift_cam_imu: 0.0024
)";

const char* kKalibrImu = R"(imu0:
  accelerometer_noise_density: 0.008
  accelerometer_random_walk: 0.1
  gyroscope_noise_density: 0.0012
  gyroscope_random_walk: 0.03
  update_rate: 1000.0
)";

// A rigid T_cam_imu for the Kalibr fixtures: the rotation above is only approximately
// orthonormal (4 digits), so the fixtures use an exact one.
std::string exactCamchain() {
  std::string s = kKalibrCamchain;
  const std::string from = "  - [0.9999, -0.0122, 0.0063, 0.0067]\n  - [0.0122, 0.9999, 0.0094, 0.0007]\n"
                           "  - [-0.0064, -0.0093, 0.9999, 0.0343]\n";
  const std::string to = "  - [0.0, -1.0, 0.0, 0.0067]\n  - [1.0, 0.0, 0.0, 0.0007]\n  - [0.0, 0.0, 1.0, 0.0343]\n";
  s.replace(s.find(from), from.size(), to);
  return s;
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  REQUIRE(pos != std::string::npos);
  text.replace(pos, from.size(), to);
  return text;
}

}  // namespace

TEST_CASE("DAVIS-IJRR17.yaml parses to the exact numbers in the file", "[calibration]") {
  const auto rig = readZeRig(kZeRig, kZeImu);
  CHECK(rig.label == "DAVIS-IJRR17");
  REQUIRE(rig.cameras.size() == 2);
  CHECK(rig.cameras[0].label == "dvs");
  CHECK(rig.cameras[1].label == "standard");
  for (const auto& s : rig.cameras) {
    const auto& c = s.camera;
    CHECK(c.width() == 240);
    CHECK(c.height() == 180);
    CHECK(c.fx() == 199.37143467278824);
    CHECK(c.fy() == 199.7078674353677);
    CHECK(c.cx() == 133.75438071590816);
    CHECK(c.cy() == 113.99216995027632);
    CHECK(c.distortion().type == DistortionType::RadTan);
    CHECK(c.distortion().k[0] == -0.38289915571515265);
    CHECK(c.distortion().k[1] == 0.18933636521343228);
    CHECK(c.distortion().k[2] == -0.0010024743349031492);
    CHECK(c.distortion().k[3] == -0.0005637766302076818);
    CHECK(c.distortion().k[4] == 0.0);
    const Eigen::Matrix4d T = s.T_B_C.matrix();
    CHECK(T(0, 3) == 0.00674696422488);
    CHECK(T(1, 3) == 0.0007279224709);
    CHECK(T(2, 3) == 0.0342573613538);
    // The rotation is re-orthonormalised through a quaternion: equal to 1e-9.
    CHECK(T(0, 1) == Approx(-0.0122374970355).margin(1e-9));
    CHECK(T(2, 0) == Approx(-0.00643835413146).margin(1e-9));
  }
  CHECK(rig.imu.acc_noise_density == 0.1);
  CHECK(rig.imu.acc_random_walk == 0.002);
  CHECK(rig.imu.gyro_noise_density == 0.05);
  CHECK(rig.imu.gyro_random_walk == 4.0e-06);
  CHECK(rig.imu.rate_hz == 1000.0);
}

TEST_CASE("a Kalibr file written by the test parses back", "[calibration]") {
  const auto dir = efio::test::scratchDir("kalibr");
  const auto cam = writeFile(dir, "camchain-imucam.yaml", exactCamchain());
  const auto imu = writeFile(dir, "imu.yaml", kKalibrImu);
  const auto rig = readKalibrRig(cam, imu);
  REQUIRE(rig.cameras.size() == 1);
  const auto& c = rig.cameras[0].camera;
  CHECK(c.fx() == 199.4);
  CHECK(c.cy() == 114.0);
  CHECK(c.distortion().k[1] == 0.19);
  CHECK(rig.time_offset_cam_imu == 2'400'000);
  // T_B_C is the inverse of T_cam_imu.
  const Eigen::Vector3d p_C(0.1, 0.2, 0.3);
  const Eigen::Vector3d p_B = rig.cameras[0].T_B_C * p_C;
  CHECK((Eigen::Vector3d(-p_B.y(), p_B.x(), p_B.z()) + Eigen::Vector3d(0.0067, 0.0007, 0.0343) - p_C).norm() < 1e-12);
  CHECK(rig.imu.gyro_noise_density == 0.0012);
  CHECK(rig.imu.acc_random_walk == 0.1);

  SECTION("and efio's Kalibr writer round-trips the same rig") {
    const auto cam2 = (dir / "written-camchain.yaml").string(), imu2 = (dir / "written-imu.yaml").string();
    efio::io::writeKalibrRig(cam2, imu2, rig);
    const auto back = readKalibrRig(cam2, imu2);
    REQUIRE(back.cameras.size() == 1);
    CHECK(back.cameras[0].camera.fx() == c.fx());
    CHECK(back.cameras[0].camera.distortion().k == c.distortion().k);
    CHECK((back.cameras[0].T_B_C.matrix() - rig.cameras[0].T_B_C.matrix()).cwiseAbs().maxCoeff() < 1e-15);
    CHECK(back.time_offset_cam_imu == rig.time_offset_cam_imu);
    CHECK(back.imu.gyro_random_walk == rig.imu.gyro_random_walk);
  }
}

TEST_CASE("the three formats give the same rig for the same camera", "[calibration]") {
  const auto dir = efio::test::scratchDir("three-formats");
  const auto ze = readZeRig(kZeRig, kZeImu);
  efio::io::writeKalibrRig((dir / "cam.yaml").string(), (dir / "imu.yaml").string(), ze);
  efio::io::writeEcdCalib((dir / "calib.txt").string(), ze.cameras[0].camera);
  const auto kalibr = readKalibrRig((dir / "cam.yaml").string(), (dir / "imu.yaml").string());
  const auto ecd = readEcdCalib((dir / "calib.txt").string());
  for (const auto* rig : {&kalibr, &ecd}) {
    const auto& a = rig->cameras[0].camera;
    const auto& b = ze.cameras[0].camera;
    CHECK(a.width() == b.width());
    CHECK(a.fx() == b.fx());
    CHECK(a.cy() == b.cy());
    CHECK(a.distortion().k == b.distortion().k);
  }
  CHECK((kalibr.cameras[0].T_B_C.matrix() - ze.cameras[0].T_B_C.matrix()).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(ecd.warnings.size() == 2);
}

TEST_CASE("ECD calib.txt reads intrinsics and warns about missing extrinsics", "[calibration]") {
  const auto dir = efio::test::scratchDir("ecd-calib");
  const auto path = writeFile(dir, "calib.txt", "199.092366542 198.82882047 132.192071378 110.712660011 "
                                                "-0.368436311798 0.150947243557 -0.000296130534385 "
                                                "-0.000759431726241 0.0\n");
  const auto rig = readEcdCalib(path);
  REQUIRE(rig.cameras.size() == 1);
  CHECK(rig.cameras[0].camera.fx() == 199.092366542);
  CHECK(rig.cameras[0].camera.distortion().k[3] == -0.000759431726241);
  CHECK(rig.cameras[0].camera.width() == 240);
  CHECK(rig.warnings[0] == path + ": calib.txt has no camera-IMU extrinsics; using identity T_B_C");

  const auto bad = writeFile(dir, "bad.txt", "199 198 132 110 -0.3 0.1\n");
  CHECK_THROWS_WITH(readEcdCalib(bad), bad + ":1: expected 'fx fy cx cy k1 k2 p1 p2 [k3]' (8 or 9 numbers)");
  const auto neg = writeFile(dir, "neg.txt", "\n-199 198 132 110 -0.3 0.1 0 0\n");
  CHECK_THROWS_WITH(readEcdCalib(neg), neg + ":2: focal lengths must be positive");
  CHECK_THROWS_WITH(readEcdCalib((dir / "none.txt").string()), (dir / "none.txt").string() + ": cannot open file");
}

TEST_CASE("each malformed Kalibr variant gives its own error", "[calibration]") {
  const auto dir = efio::test::scratchDir("kalibr-bad");
  const auto imu = writeFile(dir, "imu.yaml", kKalibrImu);
  const std::string good = exactCamchain();
  auto expectError = [&](const std::string& text, const std::string& message) {
    const auto path = writeFile(dir, "camchain.yaml", text);
    CHECK_THROWS_WITH(readKalibrRig(path, imu), path + ": " + message);
  };
  expectError(replaced(good, "  intrinsics: [199.4, 199.7, 133.8, 114.0]\n", ""), "field 'cam0.intrinsics': missing");
  expectError(replaced(good, "[199.4, 199.7, 133.8, 114.0]", "[199.4, 199.7, 133.8]"),
              "field 'cam0.intrinsics': expected 4 numbers, got 3");
  expectError(replaced(good, "[199.4, 199.7, 133.8, 114.0]", "[199.4, abc, 133.8, 114.0]"),
              "field 'cam0.intrinsics[1]': cannot read 'abc' as a number");
  expectError(replaced(good, "  - [0.0, 0.0, 0.0, 1.0]\n", ""), "field 'cam0.T_cam_imu': expected a 4x4 matrix (4 rows)");
  expectError(replaced(good, "[1.0, 0.0, 0.0, 0.0007]", "[1.0, 0.0, 0.0]"),
              "field 'cam0.T_cam_imu[1]': expected a 4x4 matrix (4 numbers per row), got 3");
  expectError(replaced(good, "[0.0, -1.0, 0.0, 0.0067]", "[0.0, -2.0, 0.0, 0.0067]"),
              "field 'cam0.T_cam_imu': not a rigid transform (rotation part is not orthonormal with det +1)");
  expectError(replaced(good, "[0.0, 0.0, 0.0, 1.0]", "[0.0, 0.0, 0.5, 1.0]"),
              "field 'cam0.T_cam_imu': not a rigid transform (last row must be 0 0 0 1)");
  expectError(replaced(good, "distortion_model: radtan", "distortion_model: fov"),
              "field 'cam0.distortion_model': unknown distortion model 'fov' (radtan, equidistant or none)");
  expectError(replaced(good, "[-0.38, 0.19, -0.001, -0.0006]", "[-0.38, 0.19, -0.001]"),
              "field 'cam0.distortion_coeffs': expected 4 to 5 coefficients for 'radtan', got 3");
  expectError(replaced(good, "camera_model: pinhole", "camera_model: omni"),
              "field 'cam0.camera_model': unsupported camera model 'omni' (only pinhole)");
  expectError("cam1: {}\n", "field 'cam0': missing (no camera in the file)");
  const auto broken = writeFile(dir, "broken.yaml", "cam0: [1, 2\n");
  CHECK_THROWS_AS(readKalibrRig(broken, imu), efio::FileError);
}

TEST_CASE("a negative noise density or missing IMU field names the field", "[calibration]") {
  const auto dir = efio::test::scratchDir("imu-bad");
  const auto cam = writeFile(dir, "camchain.yaml", exactCamchain());
  const auto neg = writeFile(dir, "neg.yaml", replaced(kKalibrImu, "gyroscope_noise_density: 0.0012", "gyroscope_noise_density: -0.0012"));
  CHECK_THROWS_WITH(readKalibrRig(cam, neg), neg + ": field 'imu0.gyroscope_noise_density': must not be negative (got -0.0012)");
  const auto missing = writeFile(dir, "missing.yaml", replaced(kKalibrImu, "  update_rate: 1000.0\n", ""));
  CHECK_THROWS_WITH(readKalibrRig(cam, missing), missing + ": field 'imu0.update_rate': missing");
  const auto flat = writeFile(dir, "flat.yaml", "accelerometer_noise_density: 0.1\naccelerometer_random_walk: 0.002\n"
                                                "gyroscope_noise_density: 0.05\ngyroscope_random_walk: 4.0e-06\nupdate_rate: 200\n");
  CHECK(readKalibrRig(cam, flat).imu.rate_hz == 200.0);
}

TEST_CASE("each malformed ze rig variant gives its own error", "[calibration]") {
  const auto dir = efio::test::scratchDir("ze-bad");
  std::ifstream in(kZeRig);
  const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto expectError = [&](const std::string& text, const std::string& message) {
    const auto path = writeFile(dir, "rig.yaml", text);
    CHECK_THROWS_WITH(readZeRig(path, kZeImu), path + ": " + message);
  };
  expectError(replaced(good, "      cols: 1\n      rows: 4\n      data: [199.37143467278824",
                       "      cols: 1\n      rows: 3\n      data: [199.37143467278824"),
              "field 'cameras[0].camera.intrinsics': expected a 4x1 matrix, got 3x1");
  expectError(replaced(good, "data: [199.37143467278824, 199.7078674353677, 133.75438071590816, 113.99216995027632]",
                       "data: [199.37143467278824, 199.7078674353677, 133.75438071590816]"),
              "field 'cameras[0].camera.intrinsics.data': expected 4 numbers for a 4x1 matrix, got 3");
  expectError(replaced(good, "    image_width: 240\n", ""), "field 'cameras[0].camera.image_width': missing");
  expectError(replaced(good, "  T_B_C:\n    cols: 4\n    rows: 4\n", "  T_B_C:\n    cols: 3\n    rows: 4\n"),
              "field 'cameras[0].T_B_C': expected a 4x4 matrix, got 4x3");
  expectError(replaced(good, "[0.999905117246, -0.0122374970355", "[1.999905117246, -0.0122374970355"),
              "field 'cameras[0].T_B_C': not a rigid transform (rotation part is not orthonormal with det +1)");
  expectError(replaced(good, "type: radial-tangential", "type: fisheye624"),
              "field 'cameras[0].camera.distortion.type': unknown distortion model 'fisheye624' (radtan, equidistant or none)");
  expectError("label: x\n", "field 'cameras': missing");
}
