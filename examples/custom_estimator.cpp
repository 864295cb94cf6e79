// A user's own estimator variant, composed at compile time: the paper's policies with the
// depth of motion compensation interpolated between landmarks (InterpolatedDepth) and a
// detector of their own (a trivial one: a fixed grid of points). See
// docs/writing-a-policy.md. Runs on a short simulated sequence and prints its accuracy.
#include <cstdio>

#include "efio/core/memory_source.hpp"
#include "efio/estimator/run.hpp"
#include "efio/eval/metrics.hpp"
#include "efio/plugins/sim/simulator.hpp"

namespace {

// A Detector policy: every `step` pixels, where no feature is tracked nearby.
struct GridDetector {
  struct Params {
    int step = 20;
  };
  GridDetector() = default;
  explicit GridDetector(Params p) : p_(p) {}
  void detect(const cv::Mat& image, std::span<const Eigen::Vector2f> tracked, std::vector<Eigen::Vector2f>& out) const {
    out.clear();
    for (int y = p_.step; y < image.rows - p_.step; y += p_.step)
      for (int x = p_.step; x < image.cols - p_.step; x += p_.step) {
        const Eigen::Vector2f c(static_cast<float>(x), static_cast<float>(y));
        bool free = true;
        for (const auto& t : tracked) free = free && (t - c).norm() > static_cast<float>(p_.step) / 2;
        if (free) out.push_back(c);
      }
  }
  Params p_;
};
static_assert(efio::features::Detector<GridDetector>);

// The configuration: which policies, which sensors.
struct MyConfig : efio::estimator::PaperPolicies {
  static constexpr const char* name = "mine";
  static constexpr bool use_events = true, use_frames = true;
  using Depth = efio::events::InterpolatedDepth;
  using Detector = GridDetector;
};
static_assert(efio::estimator::Config<MyConfig>);

}  // namespace

int main() {
  efio::sim::SimParams sp;
  sp.trajectory.duration = 5.0;
  efio::sim::SimSource sim(sp);
  efio::estimator::Params<MyConfig> params;  // the policies' own parameters are in here too
  params.detector.step = 24;
  const auto result = efio::estimator::run<MyConfig>(sim, sp.rig, params);
  const auto m = efio::eval::evaluate(result.ground_truth, result.estimate);
  std::printf("%s: %zu poses, mean position error %.3f %% of %.2f m\n", MyConfig::name, m.poses, m.mean_position_error_percent,
              m.distance);
  return 0;
}
