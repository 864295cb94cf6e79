#pragma once
// The DAVIS 240C of the Event Camera Dataset (its DAVIS-IJRR17.yaml: pinhole with radtan
// distortion), the camera of efio_sim's rig, the benchmarks and the camera tests.
#include "efio/camera/camera.hpp"

namespace efio::camera {

inline Camera davisIjrr17() {
  Distortion d;
  d.type = DistortionType::RadTan;
  d.k = {-0.38289915571515265, 0.18933636521343228, -0.0010024743349031492, -0.0005637766302076818, 0.0};
  return Camera(240, 180, 199.37143467278824, 199.7078674353677, 133.75438071590816, 113.99216995027632, d);
}

}  // namespace efio::camera
