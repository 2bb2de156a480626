// libFuzzer target: the C API a host calls with its own data (the conditioning
// builders, exg_bundle_load_memory, exg_generate's refusals); see c_api_driver.h
// for how an input maps to calls. The builders need a bundle: the one named by
// the environment variable EXG_FUZZ_BUNDLE (tests/fuzz/run.sh bakes
// build-fuzz/seeds/bundle/plant400.exgb); without it the target aborts at start.
#include <cstdio>
#include <cstdlib>

#include "c_api_driver.h"

namespace {
exg::fuzz::CApiDriver* g_driver = nullptr;
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* path = std::getenv("EXG_FUZZ_BUNDLE");
  if (!path || !path[0]) {
    std::fprintf(stderr, "fuzz_c_api: set EXG_FUZZ_BUNDLE to a small bundle (tests/fuzz/run.sh bakes "
                         "build-fuzz/seeds/bundle/plant400.exgb)\n");
    std::abort();
  }
  g_driver = new exg::fuzz::CApiDriver;
  if (const char* why = g_driver->init(path)) {
    std::fprintf(stderr, "fuzz_c_api: EXG_FUZZ_BUNDLE=%s: %s\n", path, why);
    std::abort();
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (const char* why = g_driver->run(data, size)) {
    std::fprintf(stderr, "fuzz_c_api: %s\n", why);
    __builtin_trap();
  }
  return 0;
}
