// One generation configuration: the C descriptor's zero fields are the
// documented defaults (the header's comments and generation_defaults.h agree,
// and a zeroed descriptor generates what the explicit defaults do), and `eval`
// runs the same pipeline as `generate` for the same seed and options. And the
// C structs' sizes: a host built against an older header keeps working.
#include <doctest/doctest.h>
#include <excellgen/excellgen.h>

#include <cctype>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "generate/generation_defaults.h"
#include "support/run_cli.h"
#include "support/splat_hash.h"
#include "support/trained_bundle.h"

namespace {

// The line of excellgen.h that declares `field` inside exg_generate_desc.
std::string header_line(const std::string& field) {
  std::ifstream in(std::string(EXG_SOURCE_DIR) + "/sdk/include/excellgen/excellgen.h");
  std::string line;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line.find("typedef struct exg_generate_desc") != std::string::npos) inside = true;
    if (inside && line.find(" " + field + ";") != std::string::npos) return line;
    if (inside && line.find("} exg_generate_desc;") != std::string::npos) break;
  }
  return "";
}

std::string zero_means(const std::string& line) {
  const size_t at = line.find("0: ");
  if (at == std::string::npos) return "";
  size_t end = at + 3;
  while (end < line.size() && (std::isdigit(static_cast<unsigned char>(line[end])) || line[end] == '.')) ++end;
  return line.substr(at + 3, end - at - 3);
}

std::string text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// The value of "name: VALUE" or "name VALUE" in a CLI's output.
std::string field(const std::string& out, const std::string& name) {
  const size_t at = out.find(name);
  if (at == std::string::npos) return "";
  size_t begin = at + name.size();
  while (begin < out.size() && (out[begin] == ':' || out[begin] == ' ')) ++begin;
  size_t end = begin;
  while (end < out.size() && std::isxdigit(static_cast<unsigned char>(out[end]))) ++end;
  return out.substr(begin, end - begin);
}

}  // namespace

TEST_CASE("generation config: the C header documents the defaults the runtime uses for zero fields") {
  namespace d = exg::defaults;
  CHECK(zero_means(header_line("seed")) == text(static_cast<double>(d::kSeed)));
  CHECK(zero_means(header_line("gca_steps")) == text(d::kGcaSteps));
  CHECK(zero_means(header_line("gca_mode_steps")) == text(d::kGcaModeSteps));
  CHECK(zero_means(header_line("patch_iterations")) == text(d::kPatchIterations));
  CHECK(zero_means(header_line("patch_vote_iterations")) == text(d::kVoteIterations));
  CHECK(zero_means(header_line("patch_feature_weight")) == text(static_cast<double>(d::kFeatureWeight)));
}

TEST_CASE("generation config: a zeroed descriptor generates what the explicit defaults do") {
  exg_context_desc cd;
  std::memset(&cd, 0, sizeof cd);
  cd.struct_size = sizeof cd;
  cd.api_version = EXG_API_VERSION;
  exg_context* ctx = nullptr;
  REQUIRE(exg_context_create(&cd, &ctx) == EXG_OK);
  exg_bundle* b = nullptr;
  REQUIRE(exg_bundle_load_file(ctx, exg::test::tiny_trained_bundle().c_str(), &b) == EXG_OK);
  const float center[3] = {0, -0.3f, 0}, half[3] = {0.25f, 0.25f, 0.25f};
  exg_conditioning* c = nullptr;
  REQUIRE(exg_conditioning_from_box(ctx, b, center, half, nullptr, &c) == EXG_OK);

  auto generate = [&](const exg_generate_desc& g) {
    exg_splats* s = nullptr;
    REQUIRE(exg_generate(ctx, b, &g, &s) == EXG_OK);
    const uint64_t h = exg::test::hash_splats(s);
    exg_splats_destroy(s);
    return h;
  };
  exg_generate_desc zero;
  std::memset(&zero, 0, sizeof zero);
  zero.struct_size = sizeof zero;
  zero.conditioning = c;
  exg_generate_desc explicit_defaults = zero;
  explicit_defaults.seed = exg::defaults::kSeed;
  explicit_defaults.gca_steps = exg::defaults::kGcaSteps;
  explicit_defaults.gca_mode_steps = exg::defaults::kGcaModeSteps;
  explicit_defaults.patch_iterations = exg::defaults::kPatchIterations;
  explicit_defaults.patch_vote_iterations = exg::defaults::kVoteIterations;
  explicit_defaults.patch_feature_weight = exg::defaults::kFeatureWeight;
  explicit_defaults.search = EXG_SEARCH_EXACT;
  explicit_defaults.placement.scale = 1;
  const uint64_t from_zero = generate(zero);
  CHECK(from_zero == generate(explicit_defaults));
  // The seed is one input: another seed gives other splats.
  exg_generate_desc seed2 = explicit_defaults;
  seed2.seed = 2;
  CHECK(generate(seed2) != from_zero);

  exg_conditioning_destroy(c);
  exg_bundle_destroy(b);
  exg_context_destroy(ctx);
}

TEST_CASE("generation config: eval --fast --seeds N makes the voxels generate --fast --seed N makes") {
  const std::string bundle = exg::test::tiny_trained_bundle();
  const std::string volume = " --volume box:-0.3,-0.5,-0.3,0.3,0.1,0.3 --fast --threads 2 --patch-iterations 3";
  for (int seed : {3, 4}) {
    const exg::test::RunResult gen =
        exg::test::run_cli("generate " + bundle + volume + " --seed " + std::to_string(seed) +
                           " --stats --out /tmp/exg_test_config_gen.ply");
    REQUIRE_MESSAGE(gen.exit_code == 0, gen.out);
    const exg::test::RunResult ev =
        exg::test::run_cli("eval " + bundle + volume + " --seeds " + std::to_string(seed) + " --method full");
    REQUIRE_MESSAGE(ev.exit_code == 0, ev.out);
    const std::string from_generate = field(gen.out, "voxel_digest");
    CHECK(from_generate.size() == 16);
    CHECK(from_generate == field(ev.out, "voxel_digest"));
  }
  // Seeds start at 1 on the command line (0 is the C API's "default").
  const exg::test::RunResult zero = exg::test::run_cli("generate " + bundle + volume + " --seed 0 --out /tmp/exg_test_config_gen.ply");
  CHECK(zero.exit_code == 1);
  CHECK(zero.out.find("--seed") != std::string::npos);
  const exg::test::RunResult zero_eval = exg::test::run_cli("eval " + bundle + volume + " --seeds 2,0");
  CHECK(zero_eval.exit_code == 1);
  CHECK(zero_eval.out.find("--seeds: seeds start at 1") != std::string::npos);
  // The shared binder names a vote count above the iterations, for both commands.
  for (const char* cmd : {"generate", "eval"}) {
    const std::string out = std::string(cmd) == "generate" ? " --out /tmp/exg_test_config_gen.ply" : "";
    const exg::test::RunResult votes =
        exg::test::run_cli(std::string(cmd) + " " + bundle + volume + " --vote-iterations 4" + out);
    CHECK(votes.exit_code == 1);
    CHECK_MESSAGE(votes.out.find("--vote-iterations must not exceed --patch-iterations (3)") != std::string::npos, votes.out);
  }
  std::remove("/tmp/exg_test_config_gen.ply");
}

TEST_CASE("c api: a host built against an older header (smaller structs) works; other sizes are refused by name") {
  std::vector<std::string> messages;
  exg_context_desc cd;
  std::memset(&cd, 0, sizeof cd);
  cd.struct_size = sizeof cd;
  cd.api_version = (EXG_API_VERSION_MAJOR << 16) | 2;  // the 0.2 header, before exg_generate_stats.from_cache
  cd.logger.log = [](void* user, exg_log_level, uint32_t, const char* m) {
    static_cast<std::vector<std::string>*>(user)->push_back(m);
  };
  cd.logger.user = &messages;
  exg_context* ctx = nullptr;
  REQUIRE(exg_context_create(&cd, &ctx) == EXG_OK);
  exg_bundle* b = nullptr;
  REQUIRE(exg_bundle_load_file(ctx, exg::test::tiny_trained_bundle().c_str(), &b) == EXG_OK);
  const float center[3] = {0, -0.3f, 0}, half[3] = {0.2f, 0.2f, 0.2f};
  exg_conditioning* c = nullptr;
  REQUIRE(exg_conditioning_from_box(ctx, b, center, half, nullptr, &c) == EXG_OK);
  exg_generate_desc g;
  std::memset(&g, 0, sizeof g);
  g.struct_size = sizeof g;
  g.conditioning = c;
  g.search = EXG_SEARCH_FAST;
  exg_splats* s = nullptr;
  REQUIRE(exg_generate(ctx, b, &g, &s) == EXG_OK);

  // The 0.2 layout of exg_generate_stats ends before from_cache: those bytes stay the host's.
  const size_t old_size = offsetof(exg_generate_stats, from_cache);
  exg_generate_stats st;
  std::memset(&st, 0xAB, sizeof st);
  st.struct_size = static_cast<uint32_t>(old_size);
  REQUIRE(exg_splats_stats(s, &st) == EXG_OK);
  CHECK(st.struct_size == old_size);
  CHECK(st.splats > 0);
  const uint8_t* tail = reinterpret_cast<const uint8_t*>(&st) + old_size;
  for (size_t i = 0; i < sizeof st - old_size; ++i) CHECK(tail[i] == 0xAB);
  // This header's layout gets the new field.
  std::memset(&st, 0xAB, sizeof st);
  st.struct_size = sizeof st;
  REQUIRE(exg_splats_stats(s, &st) == EXG_OK);
  CHECK(st.from_cache == 0);
  // Smaller than the first release or larger than this library's: refused, naming the range.
  for (uint32_t bad : {static_cast<uint32_t>(old_size - 8), static_cast<uint32_t>(sizeof st + 8)}) {
    st.struct_size = bad;
    CHECK(exg_splats_stats(s, &st) == EXG_ERROR_STRUCT_SIZE);
  }
  REQUIRE(!messages.empty());
  CHECK(messages.back().find("exg_splats_stats: out->struct_size " + std::to_string(sizeof st + 8)) != std::string::npos);
  CHECK(messages.back().find(std::to_string(old_size) + ".." + std::to_string(sizeof st)) != std::string::npos);
  g.struct_size = sizeof g + 4;
  exg_splats* none = nullptr;
  CHECK(exg_generate(ctx, b, &g, &none) == EXG_ERROR_STRUCT_SIZE);
  CHECK(messages.back().find("desc->struct_size") != std::string::npos);

  exg_splats_destroy(s);
  exg_conditioning_destroy(c);
  exg_bundle_destroy(b);
  exg_context_destroy(ctx);
}

TEST_CASE("c api: every message id has its stable name") {
  // The header's enumerators, read from the header itself: each must name itself.
  std::ifstream in(std::string(EXG_SOURCE_DIR) + "/sdk/include/excellgen/excellgen.h");
  std::string line;
  int seen = 0;
  while (std::getline(in, line)) {
    const size_t at = line.find("EXG_MSG_");
    const size_t eq = line.find(" = ");
    if (at == std::string::npos || eq == std::string::npos || eq < at) continue;
    const std::string name = line.substr(at, eq - at);
    const uint32_t id = static_cast<uint32_t>(std::stoul(line.substr(eq + 3)));
    CHECK_MESSAGE(std::string(exg_message_name(id)) == name, name);
    ++seen;
  }
  CHECK(seen >= 17);
  CHECK(std::string(exg_message_name(4242)) == "EXG_MSG_UNKNOWN");
}
