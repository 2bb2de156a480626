// `excellgen render --backend vulkan`: same views as the CPU backend, --frames
// timing lines, and a clear error for an unknown backend.
#include <doctest/doctest.h>

#include <cstdlib>
#include <string>

#include "support/run_cli.h"

namespace {
const std::string kPlant = std::string(EXG_SHARED_DATA) + "/exemplars/plant/plant.splat";
}

TEST_CASE("cli: render --backend vulkan --frames prints the frame time split") {
  setenv("VK_DRIVER_FILES", "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json", 0);  // as the other Vulkan tests
  // Under ASan the tool would report Mesa's process-lifetime allocations, left
  // unreachable when the loader unloads the driver, as leaks (the unit tests pin
  // the driver instead, see support/vulkan_fixture.h): no leak check for this run.
  const char* asan = std::getenv("ASAN_OPTIONS");
  const std::string saved = asan != nullptr ? asan : "";
  setenv("ASAN_OPTIONS", (saved.empty() ? std::string("detect_leaks=0") : saved + ":detect_leaks=0").c_str(), 1);
  const exg::test::RunResult r = exg::test::run_cli("render " + kPlant +
                                                    " --out /tmp/exg_vk_cli.png --width 160 --height 90 --view 2 "
                                                    "--backend vulkan --frames 3");
  if (asan != nullptr) setenv("ASAN_OPTIONS", saved.c_str(), 1);
  else unsetenv("ASAN_OPTIONS");
  if (r.exit_code != 0 && r.out.find("no Vulkan") != std::string::npos) {
    MESSAGE("skipped: " << r.out);
    return;
  }
#ifdef EXG_WITH_VULKAN
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  for (const char* key : {"frame_ms: ", "preprocess_ms: ", "sort_ms: ", "draw_ms: ", "view: 2", "wrote: "})
    CHECK_MESSAGE(r.out.find(key) != std::string::npos, key);
#else
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("not in this build") != std::string::npos);
#endif
  const exg::test::RunResult bad = exg::test::run_cli("render " + kPlant + " --out /tmp/x.png --backend metal");
  CHECK(bad.exit_code == 1);
  CHECK(bad.out.find("cpu or vulkan") != std::string::npos);
}
