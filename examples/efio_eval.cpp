// efio_eval GT EST [--align se3|sim3|posyaw|none] [--from S --to S] [--new-gauge T]...:
// evaluates any pair of trajectory files (`t px py pz qx qy qz qw`) as efio_run does
// (docs/usage.md); each --new-gauge (s, as metrics.json's new_gauges_s lists them) starts
// a part aligned on its own.
#include <cstdio>
#include <iostream>
#include <string>

#include "common/options.hpp"
#include "efio/eval/metrics.hpp"
#include "efio/io/trajectory.hpp"

int main(int argc, char** argv) {
  try {
    std::string gt, est;
    efio::eval::EvalParams p;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw efio::ConfigError(a + " needs a value");
        return argv[++i];
      };
      if (a == "--align") {
        const std::string v = value();
        if (v == "se3") p.alignment = efio::eval::Alignment::SE3;
        else if (v == "sim3") p.alignment = efio::eval::Alignment::Sim3;
        else if (v == "posyaw") p.alignment = efio::eval::Alignment::PosYaw;
        else if (v == "none") p.alignment = efio::eval::Alignment::None;
        else throw efio::ConfigError("--align must be se3, sim3, posyaw or none, not '" + v + "'");
      } else if (a == "--from") p.align_from = efio::examples::number<double>(a, value());
      else if (a == "--to") p.align_to = efio::examples::number<double>(a, value());
      else if (a == "--new-gauge") p.new_gauges.push_back(efio::secondsToNs(efio::examples::number<double>(a, value())));
      else if (gt.empty()) gt = a;
      else if (est.empty()) est = a;
      else throw efio::ConfigError("unexpected argument '" + a + "'");
    }
    if (est.empty()) {
      std::cerr << "usage: efio_eval GROUNDTRUTH ESTIMATE [--align se3|sim3|posyaw|none] [--from S --to S] [--new-gauge T]...\n";
      return 1;
    }
    const auto m = efio::eval::evaluate(efio::io::readTrajectory(gt), efio::io::readTrajectory(est), p);
    std::printf("poses %zu\ndistance_m %.4f\nmean_position_error_m %.6f\nmean_position_error_percent %.4f\n"
                "mean_yaw_error_deg_per_m %.4f\nate_rmse_m %.6f\nscale %.6f\n",
                m.poses, m.distance, m.mean_position_error, m.mean_position_error_percent, m.mean_yaw_error_deg_per_m,
                m.ate_rmse, m.transform.scale);
    for (const auto& [from, to] : m.aligned_on) std::printf("aligned_on_s %.3f %.3f\n", from, to);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "efio_eval: " << e.what() << '\n';
    return 1;
  }
}
