#pragma once
// What the end-to-end tests share: a simulated sequence held in memory, replayed to each
// estimator as a MemorySource.
#include "efio/core/memory_source.hpp"
#include "efio/estimator/run.hpp"
#include "efio/plugins/sim/simulator.hpp"

namespace efio::test {

struct Recorded {
  SourceInfo info;
  Batch all;
  camera::Rig rig;
};

inline Recorded simulate(const sim::SimParams& p) {
  sim::SimSource s(p);
  return Recorded{s.info(), readAll(s), p.rig};
}

/// The whole recording through the estimator of configuration C.
template <class C>
estimator::RunResult runOn(const Recorded& r, const estimator::Params<C>& p = {}) {
  MemorySource source(r.info, r.all);
  return estimator::run<C>(source, r.rig, p);
}

}  // namespace efio::test
