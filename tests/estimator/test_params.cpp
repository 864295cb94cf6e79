// The parameter table: YAML overrides, flat or nested, and the errors for bad files.
#include "efio/estimator/params_io.hpp"
#undef CHECK  // glog's CHECK, from Ceres

#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>

#include "../test_helpers.hpp"

using Params = efio::estimator::Params<efio::estimator::EventsFramesImu>;

namespace {
std::string yamlFile(const std::string& text) {
  const auto path = efio::test::scratchDir("params") / "p.yaml";
  std::ofstream(path) << text;
  return path.string();
}
}  // namespace

TEST_CASE("parameter overrides apply, flat and nested", "[estimator][params]") {
  Params p;
  efio::estimator::applyParams(yamlFile("backend.frames: 7\nwindow:\n  count: 20000\nbackend_thread: true\ninit.window: 0.5\n"), p);
  CHECK(p.backend.frames == 7);
  CHECK(p.window.count == 20000);
  CHECK(p.backend_thread);
  CHECK(p.init.still.window == efio::milliseconds(500));
}

TEST_CASE("every parameter prints with its default, once", "[estimator][params]") {
  Params p;
  std::ostringstream out;
  efio::estimator::printParams(out, p);
  CHECK(out.str().find("backend.frames: 3  #") != std::string::npos);
  CHECK(out.str().find("backend.keyframes: 5  #") != std::string::npos);
  CHECK(out.str().find("detector.threshold: 50  #") != std::string::npos);
  CHECK(out.str().find("window.count: 15000  #") != std::string::npos);
  std::set<std::string> names;
  for (const auto& n : efio::estimator::parameterTable(p)) CHECK(names.insert(n.name).second);
}

TEST_CASE("an unknown parameter or a bad value names the file, line and parameter", "[estimator][params]") {
  Params p;
  const std::string unknown = yamlFile("backend.frames: 4\nbackend.framez: 4\n");
  CHECK_THROWS_WITH(efio::estimator::applyParams(unknown, p),
                    unknown + ":2: unknown parameter 'backend.framez' (efio_run --print-params lists them)");
  const std::string bad = yamlFile("detector:\n  threshold: fifty\n");
  CHECK_THROWS_WITH(efio::estimator::applyParams(bad, p), bad + ":2: parameter 'detector.threshold': cannot read 'fifty'");
}
