// efio_run as a user runs it: the files it writes, and its errors.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

#include "efio/core/memory_source.hpp"
#include "efio/io/calibration.hpp"
#include "efio/io/trajectory.hpp"
#include "efio/plugins/ecd/ecd_writer.hpp"
#ifdef EFIO_HAVE_ROSBAG2
#include "efio/plugins/rosbag2/rosbag2_writer.hpp"
#endif
#ifdef EFIO_HAVE_HDF5
#include "efio/plugins/hdf5/mvsec_writer.hpp"
#endif
#include "efio/plugins/sim/simulator.hpp"
#include "../test_helpers.hpp"

namespace fs = std::filesystem;

namespace {

using Run = efio::test::ProgramRun;
Run efioRun(const std::string& args) { return efio::test::runProgram(EFIO_RUN_BIN, args); }

// The number after `"key": ` in a JSON text.
double jsonNumber(const std::string& json, const std::string& key) {
  const auto at = json.find("\"" + key + "\": ");
  REQUIRE(at != std::string::npos);
  return std::stod(json.substr(at + key.size() + 4));
}

// An ECD folder of `batch` with an ECD calib.txt of the DAVIS 240 (240x180).
fs::path ecdFolder(const std::string& name, const efio::Batch& batch) {
  const fs::path dir = efio::test::scratchDir(name);
  efio::ecd::EcdWriter w(dir);
  w.write(batch);
  w.close();
  std::ofstream(dir / "calib.txt") << "199.0 199.0 120.0 90.0 0 0 0 0\n";
  return dir;
}

// An ECD folder `dir`/data of `batch` with the Kalibr files of `rig` beside it, as
// efio_run finds them by default.
fs::path ecdFolderWithRig(const fs::path& dir, const efio::Batch& batch, const efio::camera::Rig& rig) {
  efio::ecd::EcdWriter w(dir / "data");
  w.write(batch);
  w.close();
  efio::io::writeKalibrRig((dir / "data" / "camchain-imucam.yaml").string(), (dir / "data" / "imu.yaml").string(), rig);
  return dir / "data";
}

// A tiny recording: 0.1 s of IMU at rest, events and 2 frames of the given size.
efio::Batch tinyRecording(int width, int height, bool imu) {
  efio::Batch b;
  for (int i = 0; i <= 100; ++i) {
    const efio::Timestamp t = 1'000'000'000 + i * 1'000'000LL;
    if (imu) b.imu.push_back({t, Eigen::Vector3d(0, 0, 9.81), Eigen::Vector3d::Zero()});
    b.events.push_back({t, static_cast<std::uint16_t>(i % width), 7, true});
  }
  for (int k = 0; k < 2; ++k) b.frames.push_back({1'000'000'000 + k * 50'000'000LL, cv::Mat(height, width, CV_8UC1, cv::Scalar(80)), {}});
  return b;
}
std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("efio_run on the built-in sequence writes every report file, consistently", "[e2e][programs]") {
  const fs::path out = efio::test::scratchDir("efio_run");
  const Run r = efioRun("--sim-duration 5 --mode fi --out " + out.string());
  INFO(r.output);
  REQUIRE(r.status == 0);
  CHECK(r.output.find("mean err %") != std::string::npos);
  // The process's timing as a user times it: its parts add up to no more than the whole.
  const auto process = r.output.find("process: ");
  REQUIRE(process != std::string::npos);
  double total = 0, data = 0, startup = -1, estimator = 0, reading = 0, outputs = 0, setup = 0;
  REQUIRE(std::sscanf(r.output.c_str() + process,
                      "process: %lf s for %lf s of data in 1 mode(s), %*fx real time per mode (start-up %lf s, estimator %lf s, "
                      "reading %lf s, outputs %lf s, opening or simulating the data %lf s)",
                      &total, &data, &startup, &estimator, &reading, &outputs, &setup) == 7);
  CHECK(data > 4.0);
  CHECK(startup >= 0);  // loading the program: before main, from /proc/self/stat
  CHECK(startup < total);
  CHECK(estimator > 0);
  CHECK(startup + estimator + reading + outputs + setup <= total + 0.02);
  const fs::path d = out / "fi";
  for (const char* f : {"trajectory.txt", "stamped_traj_estimate.txt", "stamped_groundtruth.txt", "eval_cfg.yaml", "metrics.json",
                        "timing.json", "trajectory_top.png", "position_error.png", "relative_error.png"})
    CHECK(fs::exists(d / f));
  const auto trajectory = efio::io::readTrajectory((d / "trajectory.txt").string());
  const std::string metrics = slurp(d / "metrics.json");
  // metrics.json counts the poses of trajectory.txt within the ground truth's span.
  const auto poses = static_cast<std::size_t>(jsonNumber(metrics, "poses"));
  CHECK(poses <= trajectory.size());
  CHECK(poses + 2 >= trajectory.size());
  CHECK(slurp(d / "timing.json").find("\"frames\": " + std::to_string(trajectory.size()) + ",") != std::string::npos);
  CHECK(slurp(d / "eval_cfg.yaml").find("align_type: se3") != std::string::npos);
  // diagnostics.csv: a row per pose; its velocity is the trajectory's (the camera's
  // differs from the body's by the lever arm's cm/s, not by the tenths a wrong frame or
  // unit would give).
  std::istringstream csv(slurp(d / "diagnostics.csv"));
  std::string header, row;
  std::getline(csv, header);
  CHECK(header.ends_with(",imu_chi2,vx,vy,vz,bgx,bgy,bgz,bax,bay,baz"));
  std::vector<Eigen::Vector3d> v;
  while (std::getline(csv, row)) {
    std::vector<std::string> f;
    for (std::istringstream cells(row); std::getline(cells, f.emplace_back(), ',');) {}
    f.pop_back();
    REQUIRE(f.size() >= 9);
    v.emplace_back(std::stod(f[f.size() - 9]), std::stod(f[f.size() - 8]), std::stod(f[f.size() - 7]));
  }
  REQUIRE(v.size() == trajectory.size());
  std::vector<double> off;
  for (std::size_t k = 1; k + 1 < v.size(); ++k) {
    const double dt = efio::nsToSeconds(trajectory[k + 1].t - trajectory[k - 1].t);
    off.push_back((v[k] - (trajectory[k + 1].pose.translation() - trajectory[k - 1].pose.translation()) / dt).norm());
  }
  std::nth_element(off.begin(), off.begin() + off.size() / 2, off.end());
  INFO("median |v - dp/dt| " << off[off.size() / 2] << " m/s");
  CHECK(off[off.size() / 2] < 0.1);  // measured 0.03
  // efio_eval on the files efio_run wrote gives efio_run's numbers.
  const Run e = efio::test::runProgram(EFIO_EVAL_BIN, (d / "stamped_groundtruth.txt").string() + " " + (d / "trajectory.txt").string());
  INFO(e.output);
  REQUIRE(e.status == 0);
  const auto line = e.output.find("mean_position_error_percent ");
  REQUIRE(line != std::string::npos);
  CHECK(std::stod(e.output.substr(line + 28)) == Approx(jsonNumber(metrics, "mean_position_error_percent")).epsilon(1e-3));
}

TEST_CASE("efio_run on an ECD folder without ground truth writes the trajectory and says so once", "[e2e][programs]") {
  efio::sim::SimParams p;
  p.trajectory.duration = 4.0;
  efio::sim::SimSource sim(p);
  efio::Batch all = efio::readAll(sim);
  all.ground_truth.clear();
  const fs::path dir = efio::test::scratchDir("efio_run_no_gt");
  ecdFolderWithRig(dir, all, p.rig);
  const Run r = efioRun("--dataset " + (dir / "data").string() + " --mode fi --out " + (dir / "out").string());
  INFO(r.output);
  REQUIRE(r.status == 0);
  const std::string said = "efio_run: " + (dir / "data").string() + " has no ground truth: trajectory written, metrics omitted\n";
  const auto first = r.output.find(said);
  CHECK(first != std::string::npos);
  CHECK(r.output.find(said, first + 1) == std::string::npos);
  CHECK(efio::io::readTrajectory((dir / "out" / "fi" / "trajectory.txt").string()).size() > 50);
  CHECK(fs::exists(dir / "out" / "fi" / "timing.json"));
  CHECK(!fs::exists(dir / "out" / "fi" / "metrics.json"));
}

TEST_CASE("efio_run reads what the mode uses: frames + IMU not the events, events + IMU not the images", "[e2e][programs]") {
  efio::sim::SimParams p;
  p.trajectory.duration = 4.0;
  efio::sim::SimSource sim(p);
  const fs::path dir = efio::test::scratchDir("efio_run_partial");
  ecdFolderWithRig(dir, efio::readAll(sim), p.rig);
  const auto run = [&](const std::string& mode) {
    return efioRun("--dataset " + (dir / "data").string() + " --mode " + mode + " --out " + (dir / "out").string());
  };
  fs::rename(dir / "data" / "events.txt", dir / "events.txt");
  std::ofstream(dir / "data" / "events.txt") << "not an event\n";
  const Run frames = run("fi");
  INFO(frames.output);
  CHECK(frames.status == 0);
  const Run events = run("ei");
  CHECK(events.status == 1);
  CHECK(events.output.find("events.txt") != std::string::npos);

  fs::rename(dir / "events.txt", dir / "data" / "events.txt");
  for (const auto& entry : fs::directory_iterator(dir / "data" / "images"))
    if (entry.path().filename() != "frame_00000000.png") fs::remove(entry.path());  // the first gives the size
  const Run without_images = run("ei");
  INFO(without_images.output);
  CHECK(without_images.status == 0);
  CHECK(efio::io::readTrajectory((dir / "out" / "ei" / "trajectory.txt").string()).size() > 50);
  const Run needs_images = run("fi");
  CHECK(needs_images.status == 1);
  CHECK(needs_images.output.find("cannot read image 'images/frame_00000001.png'") != std::string::npos);
}

TEST_CASE("efio_run gives the same trajectory from ROS 2 bags (SQLite and MCAP), MVSEC HDF5 and one thread as from the ECD folder",
          "[e2e][programs][rosbag2][hdf5]") {
  efio::sim::SimParams p;
  p.trajectory.duration = 6.0;
  efio::sim::SimSource sim(p);
  const efio::Batch all = efio::readAll(sim);
  const fs::path dir = efio::test::scratchDir("efio_run_formats");
  const int width = sim.info().width, height = sim.info().height;
  // Each format's dataset path (a folder or a file), the ECD folder first.
  std::vector<fs::path> datasets = {dir / "ecd"};
  {
    efio::ecd::EcdWriter w(dir / "ecd");
    w.write(all);
    w.close();
#ifdef EFIO_HAVE_ROSBAG2
    efio::bag::Ros2BagWriter sqlite(dir / "sqlite", width, height);
    sqlite.write(all);
    sqlite.close();
    efio::bag::Ros2BagWriter mcap(dir / "mcap", width, height, {"mcap", "zstd"});
    mcap.write(all);
    mcap.close();
    datasets.insert(datasets.end(), {dir / "sqlite", dir / "mcap"});
#endif
#ifdef EFIO_HAVE_HDF5
    efio::hdf5::MvsecWriter mvsec(dir / "sim_data.hdf5", width, height);
    mvsec.write(all);
    mvsec.close();
    datasets.push_back(dir / "sim_data.hdf5");
#endif
  }
  efio::io::writeKalibrRig((dir / "rig.yaml").string(), (dir / "imu.yaml").string(), p.rig);
  std::vector<std::string> trajectory;
  std::vector<double> error;
  for (const fs::path& data : datasets) {
    const fs::path out = dir / ("out-" + data.stem().string());
    const Run r = efioRun("--dataset " + data.string() + " --calib " + (dir / "rig.yaml").string() + " --mode efi --out " +
                          out.string());
    INFO(data << "\n" << r.output);
    REQUIRE(r.status == 0);
    trajectory.push_back(slurp(out / "efi" / "trajectory.txt"));
    error.push_back(jsonNumber(slurp(out / "efi" / "metrics.json"), "mean_position_error_percent"));
  }
  CHECK(std::count(trajectory[0].begin(), trajectory[0].end(), '\n') > 100);
  CHECK(error[0] < 0.5);
  for (std::size_t k = 1; k < datasets.size(); ++k) {
    INFO(datasets[k]);
    CHECK(trajectory[k] == trajectory[0]);
    CHECK(error[k] == error[0]);
  }
  // The runs above read ahead on a thread of their own (on 2 cores or more); on one thread
  // the same trajectory.
  const Run one = efioRun("--dataset " + (dir / "ecd").string() + " --calib " + (dir / "rig.yaml").string() +
                          " --mode efi --threads 1 --out " + (dir / "out-one-thread").string());
  INFO(one.output);
  REQUIRE(one.status == 0);
  CHECK(slurp(dir / "out-one-thread" / "efi" / "trajectory.txt") == trajectory[0]);
}

// The real recording is 0.13 s long: too short for the static initialisation (1 s) and
// for the dynamic one (0.5 s of tracks), which efio_run says; the calib.txt takes the
// file's 346x260.
TEST_CASE("efio_run reads an AEDAT 4.0 file with a calib.txt of its size", "[e2e][programs][aedat]") {
  const fs::path dir = efio::test::scratchDir("efio_run_aedat");
  {
    std::ofstream calib(dir / "calib.txt");
    calib << "250 250 173 130 0 0 0 0 0\n";
  }
  const Run r = efioRun("--dataset " + efio::test::sourcePath("tests/data/aedat4-davis346/davis.aedat4") + " --calib " +
                        (dir / "calib.txt").string() + " --mode efi --out " + (dir / "out").string());
  INFO(r.output);
  CHECK(r.status == 0);
  CHECK_THAT(r.output, Catch::Contains("efio_run: mode efi: never initialised (static: collecting still data; dynamic: collecting "
                                       "tracks for the dynamic initialisation (0.08 of 0.50 s))\n"));
  CHECK(fs::exists(dir / "out" / "efi" / "trajectory.txt"));
}

TEST_CASE("efio_run stops with one line on a calibration of another size or a missing IMU stream", "[e2e][programs]") {
  {
    // A Kalibr calibration of the DAVIS 240C (a calib.txt has no size: it takes the sensor's).
    const fs::path dir = ecdFolder("efio_run_size", tinyRecording(346, 260, true));
    efio::io::writeKalibrRig((dir / "camchain-imucam.yaml").string(), (dir / "imu.yaml").string(), efio::sim::SimParams{}.rig);
    const Run r = efioRun("--dataset " + dir.string() + " --mode fi");
    CHECK(r.status == 1);
    const std::string said = "efio_run: " + dir.string() + ": the sensor is 346x260 but the calibration of camera 'cam0' is 240x180\n";
    CHECK(r.output.size() >= said.size());
    CHECK(r.output.substr(r.output.size() - std::min(r.output.size(), said.size())) == said);  // after the rig's warnings
  }
  {
    const fs::path dir = ecdFolder("efio_run_no_imu", tinyRecording(240, 180, false));
    fs::remove(dir / "imu.txt");  // the writer leaves an empty one: the stream is missing altogether
    const Run r = efioRun("--dataset " + dir.string() + " --mode fi");
    CHECK(r.status == 1);
    const std::string said = "efio_run: " + dir.string() + ": no IMU stream (mode fi needs one)\n";
    CHECK(r.output.substr(r.output.size() - std::min(r.output.size(), said.size())) == said);
  }
}

TEST_CASE("efio_run stops with one clear line on bad input", "[e2e][programs]") {
  const fs::path dir = efio::test::scratchDir("efio_run_errors");
  {
    std::ofstream(dir / "p.yaml") << "backend.frames: 3\nbackend.nonsense: 1\n";
    const Run r = efioRun("--params " + (dir / "p.yaml").string());
    CHECK(r.status == 1);
    CHECK(r.output == "efio_run: " + (dir / "p.yaml").string() +
                          ":2: unknown parameter 'backend.nonsense' (efio_run --print-params lists them)\n");
  }
  {
    const Run r = efioRun("--mode xyz");
    CHECK(r.status == 1);
    CHECK(r.output == "efio_run: --mode must be efi, ei, fi or all, not 'xyz'\n");
  }
  for (const char* threads : {"0", "3"}) {
    const Run r = efioRun(std::string("--threads ") + threads);
    CHECK(r.status == 1);
    CHECK(r.output == "efio_run: --threads must be 1 or 2\n");
  }
  for (const char* option : {"--threads two", "--start 5s", "--sim-duration x", "--sim-seed -1"}) {
    const Run r = efioRun(option);
    const std::string text(option), name = text.substr(0, text.find(' ')), value = text.substr(text.find(' ') + 1);
    CHECK(r.status == 1);
    CHECK(r.output == "efio_run: " + name + " takes a number, not '" + value + "'\n");
  }
  for (const char* range : {"8", "8x,1000", "8,1000dps", "8,-1000", ",1000"}) {
    const Run r = efioRun(std::string("--imu-range ") + range);
    CHECK(r.status == 1);
    CHECK(r.output == std::string("efio_run: --imu-range takes G,DPS: the accelerometer's and the gyroscope's full scale (e.g. "
                                  "8,1000), not '") + range + "'\n");
  }
  {
    const Run r = efioRun("--dataset " + (dir / "missing").string());
    CHECK(r.status == 1);
    CHECK(r.output == "efio_run: " + (dir / "missing").string() + ": no such file or directory\n");
  }
  {
    const fs::path data = ecdFolder("efio_run_no_calib", tinyRecording(240, 180, true));
    fs::remove(data / "calib.txt");
    const Run r = efioRun("--dataset " + data.string());
    CHECK(r.status == 1);
    CHECK(r.output == "efio_run: " + data.string() +
                          ": no calibration found (give --calib; the folder has no camchain-imucam.yaml or calib.txt)\n");
  }
  {
    const Run r = efioRun("--print-params");
    CHECK(r.status == 0);
    CHECK(r.output.find("backend.frames: 3") != std::string::npos);
  }
}

TEST_CASE("efio_run --live davis without a camera, or without a calibration, stops with one line", "[e2e][programs][davis]") {
  CHECK(efioRun("--live davis").output == "efio_run: --live davis needs --calib (the camera's calibration file)\n");
  CHECK(efioRun("--live usb3 --calib x.yaml").output == "efio_run: --live supports 'davis' only, not 'usb3'\n");
  const Run r = efioRun("--live davis --calib " + efio::test::sourcePath("config/davis-ijrr17/DAVIS-IJRR17.yaml"));
  CHECK(r.status == 1);
  CHECK(r.output == "efio_run: no DAVIS camera found (vendor 0x152A, products 0x841A/0x841B)\n");
}
