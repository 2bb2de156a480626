// A small trained bundle of the shared plant (the `tiny` preset, seconds to
// bake), made once per test run by the CLI, for tests of generation.
#pragma once

#include <doctest/doctest.h>

#include <string>

#include "support/run_cli.h"

namespace exg::test {

inline const std::string& tiny_trained_bundle() {
  static const std::string path = [] {
    const std::string p = "/tmp/exg_test_tiny_trained.exgb";
    const RunResult r = run_cli("bake " + std::string(EXG_SHARED_DATA) +
                                "/exemplars/plant/plant.splat --out " + p + " --preset tiny --threads 2");
    REQUIRE_MESSAGE(r.exit_code == 0, r.out);
    return p;
  }();
  return path;
}

inline const std::string& untrained_bundle() {
  static const std::string path = [] {
    const std::string p = "/tmp/exg_test_untrained.exgb";
    const RunResult r = run_cli("bake " + std::string(EXG_SHARED_DATA) + "/exemplars/plant/plant.splat --out " + p +
                                " --iterations 0");
    REQUIRE_MESSAGE(r.exit_code == 0, r.out);
    return p;
  }();
  return path;
}

}  // namespace exg::test
