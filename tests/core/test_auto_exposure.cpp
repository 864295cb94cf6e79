// The frames' auto-exposure controller (the DAVIS source's, and efio_sim's when asked).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>

#include "efio/core/auto_exposure.hpp"

TEST_CASE("auto-exposure drives the mean intensity to its target within its bounds", "[core]") {
  // A scene whose unsaturated intensity is k × exposure: 70 needs 7000 µs.
  auto shoot = [](double k, double exposure_us) { return cv::Mat(60, 80, CV_8UC1, cv::Scalar(std::min(255.0, k * exposure_us))); };
  const efio::AutoExposure ae;
  for (double start : {500.0, 4000.0, 25000.0}) {  // dark, close, saturated
    double e = start;
    int frames = 0;
    for (; frames < 30; ++frames) {
      const auto next = ae.update(shoot(0.01, e), e);
      if (!next) break;
      e = *next;
    }
    INFO("from " << start << " µs");
    CHECK(frames < 15);
    CHECK(std::abs(0.01 * e - 70) <= 3);
  }
  // A scene too dark for any exposure: the upper bound holds.
  double e = 4000;
  for (int i = 0; i < 20; ++i)
    if (auto n = ae.update(shoot(1e-4, e), e)) e = *n;
  CHECK(e == 30000);
  CHECK_FALSE(ae.update(shoot(1e-4, e), e));  // at the bound, nothing more to write
  efio::AutoExposureParams off;
  off.enabled = false;
  CHECK_FALSE(efio::AutoExposure(off).update(shoot(0.01, 500), 500));
  efio::AutoExposureParams bad;
  bad.target = 300;
  CHECK_THROWS_WITH(efio::AutoExposure(bad), "auto-exposure target must be within (0, 255)");
}
