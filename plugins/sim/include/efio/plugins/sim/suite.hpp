#pragma once
// The hard-conditions suite: simulated sequences in which each hard condition (HDR, the
// lights going out, a hover that ends, a slow drift, fast motion with long exposures,
// weak contrast and noisy events, a start in motion) appears in several forms, scenes and seeds, beside plain
// sequences. `efio_suite` runs it in all three modes; tests run a slice of it.
#include <string>
#include <vector>

#include "efio/plugins/sim/simulator.hpp"

namespace efio::sim {

/// What a sequence is judged by.
enum class SuiteMetric {
  PercentOfDistance,  ///< the paper's mean position error, % of the distance travelled
  StillHover,         ///< ATE RMSE of a hover (m)
  AfterMove,          ///< the worst position error after the hover ends (m)
};

struct SuiteCase {
  std::string name;       ///< e.g. "hdr-image-poster-g0.15"
  std::string condition;  ///< plain, hdr, lights-off, hover, fast, weak-events
  SuiteMetric metric = SuiteMetric::PercentOfDistance;
  SimParams params;
  double move_start = 0;  ///< s, AfterMove: the errors counted from here
  /// s; the data before it is dropped: the run starts in motion (and must initialise
  /// within a second of data)
  double start = 0;
  /// Judged only against the better single sensor: the condition leaves the metric scale
  /// unobservable (a slow steady drift out of a hover accelerates below the accelerometer
  /// bias), so no sensor combination can meet an absolute bound.
  bool relative_only = false;
};

/// Every case, with sequences of `duration` seconds.
std::vector<SuiteCase> hardSuite(double duration = 12.0);
/// The case named `name` (throws ConfigError listing the names when there is none).
SuiteCase suiteCase(const std::string& name, double duration = 12.0);

}  // namespace efio::sim
