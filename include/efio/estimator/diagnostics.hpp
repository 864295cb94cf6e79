#pragma once
// Per-frame diagnostics of a run as CSV, one row per output: what each sensor tracked,
// how well it agreed with the IMU prediction and the optimisation, its weight, which
// sensor was the main one, the still/hold priors, the usable frame area, the event rate,
// the IMU consistency, the velocity and the IMU biases. A run that goes wrong shows here
// which sensor failed and when.
#include <cmath>
#include <fstream>
#include <iomanip>
#include <string>
#include <vector>

#include "efio/core/error.hpp"
#include "efio/estimator/estimator.hpp"

namespace efio::estimator {

/// The CSV header, column names in order.
inline const char* diagnosticsHeader() {
  return "t,status,gauge,main,keyframe,still,hold,hover_px,landmarks,"
         "ev_tracks,ev_persistent,ev_agreeing,ev_prediction_px,ev_residuals,ev_outliers,ev_rms_px,ev_sigma_scale,ev_latency_ms,"
         "fr_tracks,fr_persistent,fr_agreeing,fr_prediction_px,fr_residuals,fr_outliers,fr_rms_px,fr_sigma_scale,fr_latency_ms,"
         "fr_usable,event_rate,ev_window_ms,darker,imu_chi2,vx,vy,vz,bgx,bgy,bgz,bax,bay,baz";
}

inline void writeDiagnostics(const std::string& path, const std::vector<Output>& outputs) {
  std::ofstream out(path);
  if (!out) throw FileError(path, "cannot write file");
  out << diagnosticsHeader() << '\n' << std::setprecision(6);
  const auto number = [&](double v) -> std::ofstream& {
    if (std::isfinite(v)) out << v;  // an empty field: not measured
    return out;
  };
  for (const Output& o : outputs) {
    out << std::fixed << std::setprecision(6) << nsToSeconds(o.t) << std::defaultfloat << std::setprecision(4) << ','
        << toString(o.status) << ',' << o.gauge << ',' << (o.main_sensor == SensorHealth::kEvents ? "events" : "frames") << ',' << o.keyframe << ','
        << o.still << ',' << o.hold << ',';
    number(o.hover_px < 1e8 ? o.hover_px : std::nan("")) << ',' << o.landmarks_in_window;
    for (const SensorState& s : o.sensors) {
      out << ',' << s.tracks << ',' << s.persistent << ',' << s.agreeing << ',';
      number(s.prediction_px) << ',' << s.residuals << ',' << s.outliers << ',';
      number(s.rms_px) << ',' << s.sigma_scale << ',' << 1e3 * s.latency;
    }
    out << ',' << o.sensors[SensorHealth::kFrames].usable << ',' << o.event_rate << ',';
    number(1e3 * o.event_window) << ',' << o.darker << ',';
    number(o.imu_chi2 >= 0 ? o.imu_chi2 : std::nan(""));
    for (const auto* v : {&o.v_W, &o.bias.gyro, &o.bias.acc})
      for (int i = 0; i < 3; ++i) out << ',' << (*v)[i];
    out << '\n';
  }
}

}  // namespace efio::estimator
