// Inputs the libFuzzer targets (tests/fuzz) found, replayed through the same
// code paths; the Debug ASan + UBSan build is where they would fail again.
// Every finding gets its input here as a byte array, with what it was.
#include <doctest/doctest.h>

#include <cstdint>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz/c_api_driver.h"
#include "support/run_cli.h"
#include "support/trained_bundle.h"

namespace {

// fuzz_c_api's bundle: the plant's first 400 Gaussians baked untrained at
// 16/8/4, as tests/fuzz/run.sh bakes build-fuzz/seeds/bundle/plant400.exgb.
const std::string& fuzz_seed_bundle() {
  static const std::string path = [] {
    const std::string splat = "/tmp/exg_test_fuzz_plant400.splat", out = "/tmp/exg_test_fuzz_plant400.exgb";
    std::ifstream in(std::string(EXG_SHARED_DATA) + "/exemplars/plant/plant.splat", std::ios::binary);
    std::vector<char> bytes(32 * 400);
    in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    REQUIRE(in.gcount() == static_cast<std::streamsize>(bytes.size()));
    std::ofstream(splat, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    const exg::test::RunResult r = exg::test::run_cli("bake " + splat + " --out " + out +
                                                      " --iterations 0 --finest 16 --fine 8 --coarse 4 --clusters 3");
    REQUIRE_MESSAGE(r.exit_code == 0, r.out);
    return out;
  }();
  return path;
}

void replay_c_api(const uint8_t* input, size_t size) {
  exg::fuzz::CApiDriver driver;
  REQUIRE(driver.init(fuzz_seed_bundle().c_str()) == nullptr);
  const char* bad = driver.run(input, size);
  CHECK_MESSAGE(bad == nullptr, (bad ? bad : ""));
}

}  // namespace

// exg_conditioning_from_mesh with fill = 0x3f240000 (from C, any 32-bit value):
// the library compared the enum parameter directly, a load clang's UBSan reports
// as "not a valid value for type 'exg_mesh_fill'". It now reads the bits. GCC's
// UBSan does not check enum parameters, so the sanitizer half of this check is
// the same input in tests/fuzz/regressions/c_api/, replayed by tests/fuzz/run.sh.
TEST_CASE("fuzz_c_api finding: out-of-range exg_mesh_fill from a C host") {
  static const uint8_t input[] = {0x2c, 0x0c, 0xdd, 0x3f, 0x00, 0x00, 0x24, 0x3f, 0x03,
                                  0xf9, 0x00, 0x00, 0x60, 0x01, 0x00, 0x00, 0x00};
  replay_c_api(input, sizeof input);
}

// The same for exg_generate_desc::search (only a trained bundle gets that far).
TEST_CASE("C API: out-of-range enum values from C are invalid arguments") {
  exg_context_desc d{};
  d.struct_size = sizeof d;
  d.api_version = EXG_API_VERSION;
  exg_context* ctx = nullptr;
  REQUIRE(exg_context_create(&d, &ctx) == EXG_OK);
  exg_bundle* b = nullptr;
  REQUIRE(exg_bundle_load_file(ctx, exg::test::tiny_trained_bundle().c_str(), &b) == EXG_OK);
  const float pos[9] = {0, 0, 0, 0.5f, 0, 0, 0, 0.5f, 0};
  const uint32_t idx[3] = {0, 1, 2};
  exg_conditioning* c = nullptr;
  for (uint32_t fill : {2u, 0x3f240000u, 0x80000000u, 0xffffffffu}) {
    CHECK(exg_fuzz_conditioning_from_mesh(ctx, b, pos, 3, idx, 3, fill, &c) == EXG_ERROR_INVALID_ARGUMENT);
    CHECK(c == nullptr);
  }
  REQUIRE(exg_fuzz_conditioning_from_mesh(ctx, b, pos, 3, idx, 3, 0, &c) == EXG_OK);
  exg_generate_desc g{};
  g.struct_size = sizeof g;
  g.conditioning = c;
  exg_splats* s = nullptr;
  for (uint32_t search : {2u, 0x3f000000u, 0xffffffffu}) {
    CHECK(exg_fuzz_generate(ctx, b, &g, search, &s) == EXG_ERROR_INVALID_ARGUMENT);
    CHECK(s == nullptr);
  }
  exg_conditioning_destroy(c);
  exg_bundle_destroy(b);
  exg_context_destroy(ctx);
}
