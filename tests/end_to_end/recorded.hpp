#pragma once
// What the end-to-end tests share: a simulated sequence held in memory, replayed to each
// estimator as a MemorySource.
#include "efio/core/memory_source.hpp"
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

}  // namespace efio::test
