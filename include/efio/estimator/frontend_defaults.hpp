#pragma once
// The frontend's parameters as the estimator runs it, in a header without the backend's
// Ceres, for programs that run the frontend alone (bench/frontend_stages.cpp).
#include "efio/features/frontend.hpp"

namespace efio::estimator {

/// The frontend as the estimator runs it: on estimated (not true) poses, triangulation
/// accepts more angular error and less parallax (the backend refines every landmark), and
/// features re-anchor every 3 frames (each anchor costs a rotation warp of its image;
/// 3 is as accurate as 30 on the simulated sequences and 4x faster). The conditioning is
/// the spread of a track's rays, so a track whose history is mostly one place (a hover
/// that has just ended) needs more parallax than one spread evenly: 5e-5, not 1e-4, brings
/// the first landmarks after a hover within 0.08 s of the hold's end, not 0.17-0.42 s
/// (hover-move-boxes, 3 seeds; docs/results.md).
inline features::FrontendParams estimatorFrontendDefaults() {
  features::FrontendParams p;
  p.triangulation.max_angular_error = 0.01;
  p.triangulation.min_conditioning = 5e-5;
  p.max_anchor_age = 3;
  return p;
}

}  // namespace efio::estimator
