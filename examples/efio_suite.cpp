// efio_suite: the hard-conditions suite (plugins/sim suite.hpp) in all three modes, with
// the default parameters, and one table: per sequence the error of each mode and whether
// the targets hold (E+F+I < 0.5 % and within 20 % of the better of E+I and F+I; a still
// hover within 1 cm ATE; after a hover ends, within 2 cm). With --seeds N each sequence is
// simulated with N seeds (the same form and scene, another trajectory and noise) and judged
// on the mean: one seed's number is not to be believed.
//   efio_suite [--duration S] [--seeds N] [--only SUBSTRING] [--jobs N] [--params FILE.yaml] [--out FILE.md]
#include <algorithm>
#include <array>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include "common/options.hpp"
#include "common/process.hpp"
#include "efio/core/memory_source.hpp"
#include "efio/core/slice_source.hpp"
#include "efio/estimator/params_io.hpp"
#include "efio/estimator/run.hpp"
#include "efio/eval/metrics.hpp"
#include "efio/plugins/sim/suite.hpp"

using namespace efio;

namespace {

const char* kUsage = R"(usage: efio_suite [options]
  --duration S       seconds per sequence (default 12)
  --seeds N          seeds per sequence, judged on the mean (default 1)
  --only TEXT        only the sequences whose name contains TEXT (repeatable)
  --jobs N           sequences simulated and run at once (default: the number of cores)
  --params FILE      YAML overrides of estimator parameters, one set for every sequence
  --out FILE         the table as Markdown (default: efio_suite.md)
  --list             the sequences' names
Exit status 1 when a target is missed.
)";

struct ModeResult {
  double value = 0;  // the case's metric: % of distance, or m
  std::size_t resets = 0;
  double init_after = 0;  // s of data before the first estimate
  bool ok = false;   // estimated to the end, finite
};

struct Row {
  sim::SuiteCase c;
  std::vector<std::array<ModeResult, 3>> runs;  // per seed: efi, ei, fi
  ModeResult efi, ei, fi;                       // the mean over the seeds
  bool pass = false;
  std::string note;
};

// The worst error after `from` (s) of the estimate against the truth, both taken relative
// to their poses at the first estimate with the first orientations aligned: the drift
// since the start, with no alignment that a hover's millimetres could not determine.
double worstAfter(const estimator::RunResult& r, double from) {
  const StampedPose& first = r.estimate.front();
  const auto gt0 = eval::interpolateAt(r.ground_truth, first.t);
  if (!gt0) return 1e9;
  const SO3 R_est_gt = first.pose.so3() * gt0->so3().inverse();
  double worst = 0;
  for (const auto& e : r.estimate) {
    if (nsToSeconds(e.t) < from) continue;
    const auto gt = eval::interpolateAt(r.ground_truth, e.t);
    if (!gt) continue;
    const Eigen::Vector3d moved = e.pose.translation() - first.pose.translation();
    const Eigen::Vector3d truth = R_est_gt * (gt->translation() - gt0->translation());
    worst = std::max(worst, (moved - truth).norm());
  }
  return worst;
}

template <class C>
ModeResult runMode(const SourceInfo& info, const Batch& all, const sim::SuiteCase& c, const std::string& params) {
  std::unique_ptr<Source> source = std::make_unique<MemorySource>(info, all);
  if (c.start > 0) source = std::make_unique<SliceSource>(std::move(source), c.start);
  estimator::Params<C> p;
  if (!params.empty()) estimator::applyParams(params, p);
  const auto r = estimator::run<C>(*source, c.params.rig, p);
  ModeResult m;
  m.resets = r.stats.reinitializations;
  if (!r.estimate.empty()) m.init_after = nsToSeconds(r.estimate.front().t) - c.start;
  const Timestamp end = secondsToNs(c.params.trajectory.duration);
  m.ok = r.estimate.size() >= 2 && r.estimate.back().t > end - milliseconds(500);
  for (const auto& e : r.estimate) m.ok = m.ok && e.pose.translation().allFinite();
  if (!m.ok) {
    m.value = 1e9;
    return m;
  }
  switch (c.metric) {
    case sim::SuiteMetric::PercentOfDistance: m.value = eval::evaluate(r.ground_truth, r.estimate, {.new_gauges = r.new_gauges}).mean_position_error_percent; break;
    case sim::SuiteMetric::StillHover: m.value = eval::evaluate(r.ground_truth, r.estimate, {.new_gauges = r.new_gauges}).ate_rmse; break;
    case sim::SuiteMetric::AfterMove: m.value = worstAfter(r, c.move_start); break;
  }
  return m;
}

// The mean over the seeds of one mode (lost in any seed: lost).
ModeResult mean(const Row& row, std::size_t mode) {
  ModeResult m;
  m.ok = true;
  for (const auto& run : row.runs) {
    m.value += run[mode].value / static_cast<double>(row.runs.size());
    m.init_after = std::max(m.init_after, run[mode].init_after);
    m.resets += run[mode].resets;
    m.ok = m.ok && run[mode].ok;
  }
  return m;
}

void judge(Row& row) {
  row.efi = mean(row, 0);
  row.ei = mean(row, 1);
  row.fi = mean(row, 2);
  const double efi = row.efi.value, best = std::min(row.ei.value, row.fi.value);
  if (row.c.relative_only) {
    row.pass = efi <= 1.2 * best;
    if (!row.pass) row.note = "E+F+I worse than the better single sensor by > 20 %";
    return;
  }
  switch (row.c.metric) {
    case sim::SuiteMetric::PercentOfDistance:
      row.pass = efi < 0.5 && efi <= 1.2 * best;
      if (efi >= 0.5) row.note = "E+F+I >= 0.5 %";
      else if (efi > 1.2 * best) row.note = "E+F+I worse than the better single sensor by > 20 %";
      if (row.c.start > 0) {  // a start in motion: also E+I within 1 %, every mode initialised within 1 s
        const double late = std::max({row.efi.init_after, row.ei.init_after, row.fi.init_after});
        if (row.pass && row.ei.value >= 1.0) {
          row.pass = false;
          row.note = "E+I >= 1 %";
        } else if (row.pass && late > 1.0) {
          row.pass = false;
          row.note = "initialised after more than 1 s of data";
        }
      }
      break;
    case sim::SuiteMetric::StillHover:
      row.pass = efi <= 0.01;
      if (!row.pass) row.note = "ATE > 1 cm";
      break;
    case sim::SuiteMetric::AfterMove:
      row.pass = efi <= 0.02;
      if (!row.pass) row.note = "error after the move > 2 cm";
      break;
  }
}

std::string format(const ModeResult& m, sim::SuiteMetric metric) {
  char s[48];
  if (!m.ok) return "lost";
  if (metric == sim::SuiteMetric::PercentOfDistance) std::snprintf(s, sizeof s, "%.2f %%", m.value);
  else std::snprintf(s, sizeof s, "%.1f cm", 100 * m.value);
  std::string out = s;
  if (m.resets) out += " (" + std::to_string(m.resets) + " resets)";
  return out;
}

const char* metricName(sim::SuiteMetric m) {
  switch (m) {
    case sim::SuiteMetric::PercentOfDistance: return "mean error, % of distance";
    case sim::SuiteMetric::StillHover: return "ATE RMSE";
    case sim::SuiteMetric::AfterMove: return "worst error after the move";
  }
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  efio::examples::setUpProcess();
  double duration = 12;
  unsigned seeds = 1;
  std::vector<std::string> only;
  unsigned jobs = std::max(1u, std::thread::hardware_concurrency());
  std::string out = "efio_suite.md", params;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw ConfigError("efio_suite: " + a + " needs a value");
        return argv[++i];
      };
      if (a == "--duration") duration = examples::number<double>(a, value());
      else if (a == "--seeds") seeds = static_cast<unsigned>(std::max(1, examples::number<int>(a, value())));
      else if (a == "--only") only.push_back(value());
      else if (a == "--jobs") jobs = static_cast<unsigned>(std::max(1, examples::number<int>(a, value())));
      else if (a == "--out") out = value();
      else if (a == "--params") params = value();
      else if (a == "--list") {
        for (const auto& c : sim::hardSuite(duration)) std::cout << c.name << '\n';
        return 0;
      }
      else if (a == "-h" || a == "--help") {
        std::cout << kUsage;
        return 0;
      } else
        throw ConfigError("efio_suite: unknown option '" + a + "' (see --help)");
    }
    if (duration < 8) throw ConfigError("efio_suite: --duration must be at least 8 s");
    if (!params.empty()) {  // a bad file fails before any work
      estimator::Params<estimator::EventsFramesImu> p;
      estimator::applyParams(params, p);
    }
    std::vector<Row> rows;
    for (auto& c : sim::hardSuite(duration)) {
      const bool wanted = only.empty() || std::any_of(only.begin(), only.end(), [&](const std::string& s) { return c.name.find(s) != std::string::npos; });
      if (wanted) rows.push_back(Row{std::move(c), std::vector<std::array<ModeResult, 3>>(seeds), {}, {}, {}, false, {}});
    }
    if (rows.empty()) throw ConfigError("efio_suite: no sequence matches --only");
    std::atomic<std::size_t> next{0};
    std::mutex print;
    auto worker = [&] {
      for (std::size_t job; (job = next++) < rows.size() * seeds;) {
        Row& row = rows[job / seeds];
        const std::size_t k = job % seeds;
        sim::SuiteCase c = row.c;
        c.params.seed += 1000 * static_cast<unsigned>(k);  // the suite's own seeds are 20..50
        sim::SimSource s(c.params);
        const Batch all = readAll(s);
        auto& run = row.runs[k];
        run[0] = runMode<estimator::EventsFramesImu>(s.info(), all, c, params);
        run[1] = runMode<estimator::EventsImu>(s.info(), all, c, params);
        run[2] = runMode<estimator::FramesImu>(s.info(), all, c, params);
        std::lock_guard lock(print);
        std::fprintf(stderr, "efio_suite: %-26s seed %-5u efi %-18s ei %-18s fi %-18s", row.c.name.c_str(), c.params.seed,
                     format(run[0], row.c.metric).c_str(), format(run[1], row.c.metric).c_str(), format(run[2], row.c.metric).c_str());
        if (c.start > 0)  // a start in motion: when each mode gave its first pose
          std::fprintf(stderr, " first pose after %.2f / %.2f / %.2f s", run[0].init_after, run[1].init_after, run[2].init_after);
        std::fprintf(stderr, "\n");
      }
    };
    std::vector<std::thread> threads;
    for (unsigned k = 0; k < std::min<std::size_t>(jobs, rows.size() * seeds); ++k) threads.emplace_back(worker);
    for (auto& t : threads) t.join();
    for (Row& row : rows) judge(row);

    std::ostringstream md;
    md << "| sequence | condition | metric | E+F+I | E+I | F+I | target |\n|---|---|---|---|---|---|---|\n";
    std::size_t passed = 0;
    for (const Row& r : rows) {
      passed += r.pass;
      md << "| " << r.c.name << " | " << r.c.condition << " | " << metricName(r.c.metric) << " | **" << format(r.efi, r.c.metric)
         << "** | " << format(r.ei, r.c.metric) << " | " << format(r.fi, r.c.metric) << " | " << (r.pass ? (r.c.relative_only ? "met (relative only)" : "met") : "**missed**: " + r.note)
         << " |\n";
    }
    md << "\n" << passed << " of " << rows.size() << " sequences meet their targets (" << duration << " s each";
    if (seeds > 1) md << ", the mean of " << seeds << " seeds";
    md << ").\n";
    std::cout << md.str();
    std::ofstream(out) << md.str();
    return passed == rows.size() ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "efio_suite: " << e.what() << '\n';
    return 2;
  }
}
