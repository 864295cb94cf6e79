// The umbrella header compiles on its own and brings in the whole core.
#include "efio/efio.hpp"

#include <catch2/catch.hpp>

TEST_CASE("the umbrella header exposes the core types", "[umbrella]") {
  const efio::Event e{efio::milliseconds(3), 10, 20, true};
  CHECK(e.t == 3'000'000);
  CHECK(efio::nsToSeconds(efio::secondsToNs(1.25)) == 1.25);
  const efio::ImuSample s{0, Eigen::Vector3d(0, 0, 9.81), Eigen::Vector3d::Zero()};
  CHECK(s.acc.z() == 9.81);
}
