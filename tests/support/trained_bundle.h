// A small trained bundle of the shared plant (the `tiny` preset, seconds to
// bake), made once per test run by the CLI, for tests of generation.
#pragma once

#include <doctest/doctest.h>

#include <cstdlib>
#include <string>

#include "support/run_cli.h"

namespace exg::test {

// EXG_TEST_TINY_BUNDLE / EXG_TEST_UNTRAINED_BUNDLE name bundles made by the
// same command beforehand (sdk/scripts/test.sh does for the ThreadSanitizer
// tree, whose own bake would take minutes; bakes are bit-identical across builds).
inline std::string prebaked(const char* variable) {
  const char* p = std::getenv(variable);
  return p && *p ? std::string(p) : std::string();
}

inline const std::string& tiny_trained_bundle() {
  static const std::string path = [] {
    if (!prebaked("EXG_TEST_TINY_BUNDLE").empty()) return prebaked("EXG_TEST_TINY_BUNDLE");
    const std::string p = "/tmp/exg_test_tiny_trained.exgb";
    const RunResult r = run_cli("bake " + std::string(EXG_SHARED_DATA) +
                                "/exemplars/plant/plant.splat --out " + p + " --preset tiny --threads 2");
    REQUIRE_MESSAGE(r.exit_code == 0, r.out);
    return p;
  }();
  return path;
}

// The tiny bundle with a physical scale recorded (0.4 m per capture unit, as the
// quick start bakes the plant), for exemplar-scale volumes.
inline const std::string& tiny_scaled_bundle() {
  static const std::string path = [] {
    if (!prebaked("EXG_TEST_TINY_SCALED_BUNDLE").empty()) return prebaked("EXG_TEST_TINY_SCALED_BUNDLE");
    const std::string p = "/tmp/exg_test_tiny_scaled.exgb";
    const RunResult r = run_cli("bake " + std::string(EXG_SHARED_DATA) + "/exemplars/plant/plant.splat --out " + p +
                                " --preset tiny --threads 2 --metres-per-unit 0.4");
    REQUIRE_MESSAGE(r.exit_code == 0, r.out);
    return p;
  }();
  return path;
}

inline const std::string& untrained_bundle() {
  static const std::string path = [] {
    if (!prebaked("EXG_TEST_UNTRAINED_BUNDLE").empty()) return prebaked("EXG_TEST_UNTRAINED_BUNDLE");
    const std::string p = "/tmp/exg_test_untrained.exgb";
    const RunResult r = run_cli("bake " + std::string(EXG_SHARED_DATA) + "/exemplars/plant/plant.splat --out " + p +
                                " --iterations 0");
    REQUIRE_MESSAGE(r.exit_code == 0, r.out);
    return p;
  }();
  return path;
}

}  // namespace exg::test
