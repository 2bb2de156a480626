// The shared plant capture and one bake of it (2 threads, no training), loaded
// once per test run and shared by every test that needs real data.
#pragma once

#include <doctest/doctest.h>

#include <string>

#include "bake/bake.h"
#include "io/scene_io.h"
#include "util/thread_pool.h"

namespace exg::test {

inline const std::string& plant_path() {
  static const std::string p = std::string(EXG_SHARED_DATA) + "/exemplars/plant/plant.splat";
  return p;
}

inline const GaussianScene& plant_scene() {
  static GaussianScene s = [] {
    GaussianScene scene;
    REQUIRE(io::read_scene_file(plant_path(), scene).ok());
    return scene;
  }();
  return s;
}

inline const BakeResult& plant_bake() {
  static BakeResult result = [] {
    ThreadPool pool(2);
    BakeOptions o;
    o.source_name = "plant.splat";
    BakeResult r;
    REQUIRE(bake_exemplar(plant_scene(), o, pool.parallel(), r).ok());
    return r;
  }();
  return result;
}

}  // namespace exg::test
