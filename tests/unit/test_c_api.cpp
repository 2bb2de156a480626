// The C API: every bad input gets its own result code and logged message id;
// generation is identical with 1, 2 and 4 threads; the host allocator gets every
// allocation back; the header works from C99.
#include <doctest/doctest.h>

#include <excellgen/excellgen.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <iterator>
#include <vector>

#include "support/splat_hash.h"
#include "support/tiled_desc.h"
#include "support/trained_bundle.h"
#include "util/thread_pool.h"

extern "C" int exg_c99_generate(const char* bundle_path, uint64_t seed, size_t* splats_out);

namespace {

using exg::test::hash_splats;

struct Host {
  std::vector<uint32_t> ids;
  std::vector<std::string> messages;
  long live_allocations = 0;
  exg::ThreadPool* pool = nullptr;
};

void host_log(void* user, exg_log_level, uint32_t id, const char* message) {
  static_cast<Host*>(user)->ids.push_back(id);
  static_cast<Host*>(user)->messages.push_back(message);
}
void* host_alloc(void* user, size_t size, size_t alignment) {
  ++static_cast<Host*>(user)->live_allocations;
  return std::aligned_alloc(alignment, (size + alignment - 1) / alignment * alignment);
}
void host_free(void* user, void* p) {
  --static_cast<Host*>(user)->live_allocations;
  std::free(p);
}
void host_parallel_for(void* user, uint32_t count, exg_task_fn task, void* data) {
  static_cast<Host*>(user)->pool->run(count, task, data);
}

exg_context_desc make_desc(Host& host) {
  exg_context_desc d;
  std::memset(&d, 0, sizeof d);
  d.struct_size = sizeof d;
  d.api_version = EXG_API_VERSION;
  d.logger.log = host_log;
  d.logger.user = &host;
  d.allocator.allocate = host_alloc;
  d.allocator.release = host_free;
  d.allocator.user = &host;
  if (host.pool) {
    d.parallel.parallel_for = host_parallel_for;
    d.parallel.user = &host;
    d.parallel.workers = static_cast<uint32_t>(host.pool->threads());
  }
  return d;
}

exg_generate_desc make_generate(const exg_conditioning* cond, uint64_t seed) {
  exg_generate_desc g;
  std::memset(&g, 0, sizeof g);
  g.struct_size = sizeof g;
  g.conditioning = cond;
  g.seed = seed;
  return g;
}

bool logged(const Host& h, exg_message_id id) {
  for (uint32_t i : h.ids)
    if (i == static_cast<uint32_t>(id)) return true;
  return false;
}

}  // namespace

TEST_CASE("c api: context creation checks pointers, struct size, version and allocator") {
  Host host;
  exg_context* ctx = nullptr;
  CHECK(exg_context_create(nullptr, &ctx) == EXG_ERROR_NULL_POINTER);
  exg_context_desc d = make_desc(host);
  d.struct_size = 8;
  CHECK(exg_context_create(&d, &ctx) == EXG_ERROR_STRUCT_SIZE);
  d = make_desc(host);
  d.api_version = EXG_API_VERSION + (1u << 16);
  CHECK(exg_context_create(&d, &ctx) == EXG_ERROR_VERSION_MISMATCH);
  CHECK(logged(host, EXG_MSG_API_VERSION));
  d = make_desc(host);
  d.allocator.release = nullptr;
  CHECK(exg_context_create(&d, &ctx) == EXG_ERROR_INVALID_ARGUMENT);
  CHECK(ctx == nullptr);
  CHECK(exg_library_api_version() == EXG_API_VERSION);
  CHECK(std::string(exg_result_string(EXG_ERROR_OVER_BUDGET)).find("budget") != std::string::npos);
  d = make_desc(host);
  REQUIRE(exg_context_create(&d, &ctx) == EXG_OK);
  exg_context_destroy(ctx);
  CHECK(host.live_allocations == 0);
}

TEST_CASE("c api: bad bundles, untrained bundles and bad conditioning get their own codes and message ids") {
  Host host;
  exg_context_desc d = make_desc(host);
  exg_context* ctx = nullptr;
  REQUIRE(exg_context_create(&d, &ctx) == EXG_OK);
  exg_bundle* b = nullptr;
  CHECK(exg_bundle_load_file(ctx, "/nonexistent/plant.exgb", &b) == EXG_ERROR_IO);
  CHECK(logged(host, EXG_MSG_BUNDLE_REJECTED));
  CHECK(exg_bundle_load_file(ctx, nullptr, &b) == EXG_ERROR_NULL_POINTER);
  CHECK(logged(host, EXG_MSG_NULL_POINTER));
  std::ifstream f(exg::test::untrained_bundle(), std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  REQUIRE(bytes.size() > 1000);
  CHECK(exg_bundle_load_memory(ctx, bytes.data(), bytes.size() / 2, EXG_BUNDLE_LOAD_COPY, &b) == EXG_ERROR_MALFORMED);
  std::vector<char> flipped = bytes;
  flipped[flipped.size() / 2] ^= 0x10;  // inside the Gaussian bank: only the CRC sees it
  CHECK(exg_bundle_load_memory(ctx, flipped.data(), flipped.size(), EXG_BUNDLE_LOAD_COPY, &b) == EXG_ERROR_CORRUPT);
  REQUIRE(exg_bundle_load_memory(ctx, bytes.data(), bytes.size(), EXG_BUNDLE_LOAD_COPY, &b) == EXG_OK);
  exg_bundle_info info;
  std::memset(&info, 0, sizeof info);
  info.struct_size = sizeof info;
  REQUIRE(exg_bundle_get_info(b, &info) == EXG_OK);
  CHECK(info.trained == 0);
  CHECK(info.coarse_resolution == 16);
  CHECK(info.coarse_cell_metres == 0.0);  // baked without a physical scale
  {
    // A host of API 0.5 passes the struct without coarse_cell_metres: nothing past its size is written.
    exg_bundle_info old;
    std::memset(&old, 0xAB, sizeof old);
    old.struct_size = static_cast<uint32_t>(offsetof(exg_bundle_info, coarse_cell_metres));
    REQUIRE(exg_bundle_get_info(b, &old) == EXG_OK);
    CHECK(old.coarse_resolution == 16);
    const unsigned char* tail = reinterpret_cast<const unsigned char*>(&old) + offsetof(exg_bundle_info, coarse_cell_metres);
    for (size_t i = 0; i < sizeof(double); ++i) CHECK(tail[i] == 0xAB);
  }

  exg_conditioning* c = nullptr;
  CHECK(exg_conditioning_from_cells(ctx, b, nullptr, 0, &c) == EXG_ERROR_EMPTY_CONDITIONING);
  CHECK(logged(host, EXG_MSG_CONDITIONING_EMPTY));
  const uint32_t outside[3] = {3, 16, 2};
  CHECK(exg_conditioning_from_cells(ctx, b, outside, 1, &c) == EXG_ERROR_OUTSIDE_GRID);
  CHECK(logged(host, EXG_MSG_CONDITIONING_OUTSIDE_GRID));
  const float far_center[3] = {5, 0, 0}, half[3] = {0.5f, 0.5f, 0.5f}, tiny_half[3] = {0.001f, 0.001f, 0.001f};
  CHECK(exg_conditioning_from_box(ctx, b, far_center, half, nullptr, &c) == EXG_ERROR_OUTSIDE_GRID);
  const float between[3] = {0.0f, 0.0f, 0.0f};  // a cell corner: no cell centre inside
  CHECK(exg_conditioning_from_box(ctx, b, between, tiny_half, nullptr, &c) == EXG_ERROR_EMPTY_CONDITIONING);
  const float bad_half[3] = {0.5f, -1.0f, 0.5f};
  CHECK(exg_conditioning_from_box(ctx, b, between, bad_half, nullptr, &c) == EXG_ERROR_INVALID_ARGUMENT);
  CHECK(logged(host, EXG_MSG_CONDITIONING_INVALID));
  const float tri[9] = {0, 0, 0, 0.5f, 0, 0, 0, 0.5f, 0};
  const uint32_t bad_index[3] = {0, 1, 7};
  CHECK(exg_conditioning_from_mesh(ctx, b, tri, 3, bad_index, 0, EXG_MESH_SURFACE, &c) == EXG_ERROR_EMPTY_CONDITIONING);
  CHECK(exg_conditioning_from_mesh(ctx, b, tri, 3, bad_index, 3, EXG_MESH_SURFACE, &c) == EXG_ERROR_INVALID_ARGUMENT);
  const float heights[4] = {5, 5, 5, 5};
  CHECK(exg_conditioning_from_height_field(ctx, b, heights, 2, 2, 1, &c) == EXG_ERROR_OUTSIDE_GRID);
  // Points: every one outside, none given, NULL, NaN; two in one cell and one in another give 2 cells.
  const float far_points[6] = {3, 0, 0, 0, -1.5f, 0};
  CHECK(exg_conditioning_from_points(ctx, b, far_points, 2, &c) == EXG_ERROR_OUTSIDE_GRID);
  CHECK(exg_conditioning_from_points(ctx, b, far_points, 0, &c) == EXG_ERROR_EMPTY_CONDITIONING);
  CHECK(exg_conditioning_from_points(ctx, b, nullptr, 2, &c) == EXG_ERROR_NULL_POINTER);
  const float nan_points[3] = {0, std::nanf(""), 0};
  CHECK(exg_conditioning_from_points(ctx, b, nan_points, 1, &c) == EXG_ERROR_INVALID_ARGUMENT);
  CHECK(host.messages.back().find("point 0 y is NaN") != std::string::npos);
  const float points[9] = {0.01f, 0.01f, 0.01f, 0.1f, 0.1f, 0.1f, -0.5f, 0.9f, 0.3f};
  REQUIRE(exg_conditioning_from_points(ctx, b, points, 3, &c) == EXG_OK);
  const uint32_t* point_cells = nullptr;
  size_t point_count = 0;
  REQUIRE(exg_conditioning_cells(c, &point_cells, &point_count) == EXG_OK);
  CHECK(point_count == 2);
  exg_conditioning_destroy(c);
  c = nullptr;
  REQUIRE(exg_conditioning_from_box(ctx, b, between, half, nullptr, &c) == EXG_OK);
  const uint32_t* cells = nullptr;
  size_t count = 0;
  REQUIRE(exg_conditioning_cells(c, &cells, &count) == EXG_OK);
  CHECK(count == 8 * 8 * 8);

  exg_splats* s = nullptr;
  exg_generate_desc g = make_generate(c, 1);
  CHECK(exg_generate(ctx, b, &g, &s) == EXG_ERROR_UNTRAINED_BUNDLE);
  CHECK(logged(host, EXG_MSG_BUNDLE_UNTRAINED));
  CHECK(exg_generate(ctx, b, nullptr, &s) == EXG_ERROR_NULL_POINTER);
  g.struct_size = 4;
  CHECK(exg_generate(ctx, b, &g, &s) == EXG_ERROR_STRUCT_SIZE);
  CHECK(logged(host, EXG_MSG_STRUCT_SIZE));
  CHECK(exg_generate(nullptr, b, &g, &s) == EXG_ERROR_NULL_POINTER);
  CHECK(s == nullptr);
  exg_conditioning_destroy(c);
  exg_bundle_destroy(b);
  exg_context_destroy(ctx);
  CHECK(host.live_allocations == 0);
}

TEST_CASE("c api: generation is bit-identical with 1, 2 and 4 threads; budgets and parameters are checked") {
  Host host;
  exg_context_desc d = make_desc(host);
  exg_context* serial = nullptr;
  REQUIRE(exg_context_create(&d, &serial) == EXG_OK);
  exg_bundle* b = nullptr;
  REQUIRE(exg_bundle_load_file(serial, exg::test::tiny_trained_bundle().c_str(), &b) == EXG_OK);
  const float center[3] = {0, -0.2f, 0}, half[3] = {0.45f, 0.4f, 0.45f};
  exg_conditioning* c = nullptr;
  REQUIRE(exg_conditioning_from_box(serial, b, center, half, nullptr, &c) == EXG_OK);
  exg_generate_desc g = make_generate(c, 7);
  g.placement.translation[0] = 10;
  g.placement.scale = 2;
  g.search = EXG_SEARCH_FAST;  // the exact search is covered by the patch tests; fast keeps this test quick
  exg_splats* s1 = nullptr;
  REQUIRE(exg_generate(serial, b, &g, &s1) == EXG_OK);
  CHECK(logged(host, EXG_MSG_GENERATED));
  exg_generate_stats st;
  std::memset(&st, 0, sizeof st);
  st.struct_size = sizeof st;
  REQUIRE(exg_splats_stats(s1, &st) == EXG_OK);
  exg_splats_data data;
  REQUIRE(exg_splats_view(s1, &data) == EXG_OK);
  CHECK(data.count == st.splats);
  CHECK(data.count > 0);
  CHECK(st.voxels > 0);
  double mean_x = 0;
  for (size_t i = 0; i < data.count; ++i) mean_x += data.positions[3 * i];
  CHECK(mean_x / static_cast<double>(data.count) > 8.0);  // placed around x = 10
  const uint64_t h1 = hash_splats(s1);
  for (int threads : {2, 4}) {
    exg::ThreadPool pool(threads);
    Host h2;
    h2.pool = &pool;
    exg_context_desc d2 = make_desc(h2);
    exg_context* par = nullptr;
    REQUIRE(exg_context_create(&d2, &par) == EXG_OK);
    exg_splats* s2 = nullptr;
    REQUIRE(exg_generate(par, b, &g, &s2) == EXG_OK);
    CHECK_MESSAGE(hash_splats(s2) == h1, threads << " threads");
    exg_splats_destroy(s2);
    exg_context_destroy(par);
    CHECK(h2.live_allocations == 0);
  }
  exg_splats* s3 = nullptr;
  g.seed = 8;
  REQUIRE(exg_generate(serial, b, &g, &s3) == EXG_OK);
  CHECK(hash_splats(s3) != h1);
  exg_splats_destroy(s3);
  g.memory_budget_bytes = 1000;
  CHECK(exg_generate(serial, b, &g, &s3) == EXG_ERROR_OVER_BUDGET);
  CHECK(logged(host, EXG_MSG_OVER_BUDGET));
  g.memory_budget_bytes = 0;
  g.patch_vote_iterations = 9;
  CHECK(exg_generate(serial, b, &g, &s3) == EXG_ERROR_INVALID_ARGUMENT);
  g.patch_vote_iterations = 0;
  g.placement.rotation[0] = 2;
  CHECK(exg_generate(serial, b, &g, &s3) == EXG_ERROR_INVALID_ARGUMENT);
  CHECK(host.messages.back().find("orthonormal") != std::string::npos);
  g.placement.rotation[0] = 0;
  g.flags = 0x80;
  CHECK(exg_generate(serial, b, &g, &s3) == EXG_ERROR_INVALID_ARGUMENT);
  CHECK(host.messages.back().find("flag") != std::string::npos);
  g.flags = EXG_GENERATE_STRICT_VOTE;
  g.seed = 7;
  REQUIRE(exg_generate(serial, b, &g, &s3) == EXG_OK);
  CHECK(hash_splats(s3) != h1);  // on this box the coverage guard keeps cells the strict vote drops
  exg_splats_destroy(s3);
  // The same seed with plain sources: the same voxels, other matches, other splats.
  g.flags = 0;
  REQUIRE(exg_generate(serial, b, &g, &s3) == EXG_OK);
  const uint64_t balanced = hash_splats(s3);
  exg_splats_destroy(s3);
  g.flags = EXG_GENERATE_PLAIN_SOURCES;
  REQUIRE(exg_generate(serial, b, &g, &s3) == EXG_OK);
  CHECK(hash_splats(s3) != balanced);
  exg_splats_destroy(s3);
  // Without the coarse context term (the paper's fine patch distance): other matches.
  g.flags = EXG_GENERATE_NO_COARSE_CONTEXT;
  REQUIRE(exg_generate(serial, b, &g, &s3) == EXG_OK);
  CHECK(hash_splats(s3) != balanced);
  exg_splats_destroy(s3);
  g.flags = 0;
  exg_splats_destroy(s1);
  exg_conditioning_destroy(c);
  exg_bundle_destroy(b);
  exg_context_destroy(serial);
  CHECK(host.live_allocations == 0);

  size_t from_c = 0;
  CHECK(exg_c99_generate(exg::test::tiny_trained_bundle().c_str(), 3, &from_c) == EXG_OK);
  CHECK(from_c > 0);
}

TEST_CASE("C API: edited tiled volumes regenerate only the changed tiles and equal a volume created from the edited cells") {
  // Two tiles along x of the tiny bundle (16-cell tiles), 3 cells deep.
  const std::vector<int32_t> cells = exg::test::box_cells(0, 32, 0, 2, 0, 3);
  const exg_tiled_desc td = exg::test::tiled_cells_desc(cells, 5);
  Host host;
  const exg_context_desc cd = make_desc(host);
  exg_context* ctx = nullptr;
  REQUIRE(exg_context_create(&cd, &ctx) == EXG_OK);
  exg_bundle* bundle = nullptr;
  REQUIRE(exg_bundle_load_file(ctx, exg::test::tiny_trained_bundle().c_str(), &bundle) == EXG_OK);
  exg_tiled_volume* vol = nullptr;
  REQUIRE(exg_tiled_volume_create(ctx, bundle, &td, &vol) == EXG_OK);
  auto tile_hashes = [](exg_tiled_volume* v) {
    const int32_t* tiles = nullptr;
    size_t count = 0;
    REQUIRE(exg_tiled_volume_tiles(v, &tiles, &count, nullptr) == EXG_OK);
    std::map<std::array<int32_t, 3>, uint64_t> out;
    for (size_t i = 0; i < count; ++i) {
      exg_splats* s = nullptr;
      REQUIRE(exg_tiled_volume_generate_tile(v, tiles + 3 * i, &s) == EXG_OK);
      out[{tiles[3 * i], tiles[3 * i + 1], tiles[3 * i + 2]}] = hash_splats(s);
      exg_splats_destroy(s);
    }
    return out;
  };
  const auto before = tile_hashes(vol);
  REQUIRE(before.size() == 2);

  // Remove a column at the far end of tile 1 and add a cell that starts tile (0, 1, 0).
  const int32_t* changed = nullptr;
  size_t changed_count = 0;
  const int32_t column[6] = {31, 0, 0, 31, 1, 0};
  REQUIRE(exg_tiled_volume_edit_cells(vol, EXG_CELLS_REMOVE, column, 2, &changed, &changed_count) == EXG_OK);
  REQUIRE(changed_count == 1);  // tile 1 (colour 1): nothing continues it
  CHECK((changed[0] == 1 && changed[1] == 0 && changed[2] == 0));
  const int32_t above[3] = {3, 16, 0};
  REQUIRE(exg_tiled_volume_edit_cells(vol, EXG_CELLS_ADD, above, 1, &changed, &changed_count) == EXG_OK);
  CHECK(changed_count == 3);  // the new tile and both neighbours it changes
  const auto after = tile_hashes(vol);
  CHECK(after.size() == 3);
  CHECK(after.at({1, 0, 0}) != before.at({1, 0, 0}));

  // The cells it reports make a fresh volume with the same tiles, byte for byte.
  const int32_t* now = nullptr;
  size_t now_count = 0;
  REQUIRE(exg_tiled_volume_cells(vol, &now, &now_count) == EXG_OK);
  CHECK(now_count == cells.size() / 3 - 2 + 1);
  exg_tiled_desc fd = td;
  std::vector<int32_t> copy(now, now + 3 * now_count);
  fd.cells_xyz = copy.data();
  fd.cell_count = now_count;
  exg_tiled_volume* fresh = nullptr;
  REQUIRE(exg_tiled_volume_create(ctx, bundle, &fd, &fresh) == EXG_OK);
  CHECK(tile_hashes(fresh) == after);

  // Refused, nothing changed.
  const uint32_t seven = 7;
  exg_cell_edit bad_edit;
  std::memcpy(&bad_edit, &seven, sizeof seven);
  CHECK(exg_tiled_volume_edit_cells(vol, bad_edit, above, 1, &changed, &changed_count) == EXG_ERROR_INVALID_ARGUMENT);
  CHECK(host.messages.back().find("unknown edit") != std::string::npos);
  CHECK(exg_tiled_volume_edit_cells(vol, EXG_CELLS_ADD, nullptr, 1, &changed, &changed_count) == EXG_ERROR_NULL_POINTER);
  CHECK(exg_tiled_volume_edit_cells(vol, EXG_CELLS_ADD, above, 1, nullptr, &changed_count) == EXG_ERROR_NULL_POINTER);
  CHECK(exg_tiled_volume_edit_cells(vol, EXG_CELLS_REMOVE, copy.data(), now_count, &changed, &changed_count) ==
        EXG_ERROR_INVALID_ARGUMENT);
  CHECK(host.messages.back().find("last cell") != std::string::npos);
  const int32_t far[3] = {1 << 23, 0, 0};
  CHECK(exg_tiled_volume_edit_cells(vol, EXG_CELLS_ADD, far, 1, &changed, &changed_count) == EXG_ERROR_INVALID_ARGUMENT);
  CHECK(exg_tiled_volume_cells(vol, nullptr, &now_count) == EXG_ERROR_NULL_POINTER);
  REQUIRE(exg_tiled_volume_cells(vol, &now, &now_count) == EXG_OK);
  CHECK(now_count == cells.size() / 3 - 1);
  exg_tiled_volume_destroy(fresh);
  exg_tiled_volume_destroy(vol);
  exg_bundle_destroy(bundle);
  exg_context_destroy(ctx);
}

TEST_CASE("C API: tiled volumes give each tile the same splats in any order, with 1 and 2 threads, after release; bad input is refused") {
  // A thin slab across the corner where four tiles of the tiny bundle meet (16-cell tiles).
  const std::vector<int32_t> cells = exg::test::box_cells(11, 21, 0, 2, 11, 21);
  const exg_tiled_desc td = exg::test::tiled_cells_desc(cells, 3);
  std::vector<uint64_t> reference;
  for (int threads : {2, 1}) {
    exg::ThreadPool pool(threads);
    Host host;
    host.pool = threads > 1 ? &pool : nullptr;
    const exg_context_desc cd = make_desc(host);
    exg_context* ctx = nullptr;
    REQUIRE(exg_context_create(&cd, &ctx) == EXG_OK);
    exg_bundle* bundle = nullptr;
    REQUIRE(exg_bundle_load_file(ctx, exg::test::tiny_trained_bundle().c_str(), &bundle) == EXG_OK);
    exg_tiled_volume* vol = nullptr;
    REQUIRE(exg_tiled_volume_create(ctx, bundle, &td, &vol) == EXG_OK);
    const int32_t* tiles = nullptr;
    size_t count = 0;
    uint32_t tile_cells = 0;
    REQUIRE(exg_tiled_volume_tiles(vol, &tiles, &count, &tile_cells) == EXG_OK);
    REQUIRE(count == 4);
    CHECK(tile_cells == 16);
    std::vector<uint64_t> hashes(count);
    // 2 threads: the last tile first (its dependencies come along), then the rest; 1 thread: in order, releasing as it goes.
    for (size_t k = 0; k < count; ++k) {
      const size_t i = threads > 1 ? count - 1 - k : k;
      exg_splats* s = nullptr;
      REQUIRE(exg_tiled_volume_generate_tile(vol, tiles + 3 * i, &s) == EXG_OK);
      exg_splats_data data;
      REQUIRE(exg_splats_view(s, &data) == EXG_OK);
      CHECK(data.count > 0);
      hashes[i] = hash_splats(s);
      exg_splats_destroy(s);
      if (threads == 1) CHECK(exg_tiled_volume_release_tile(vol, tiles + 3 * i) == EXG_OK);
    }
    if (reference.empty()) reference = hashes;
    CHECK(hashes == reference);
    if (threads > 1) {
      // All four held. Tiles (0,0,0) (1,0,0) (0,0,1) (1,0,1) have colours 0, 1, 5, 6 by the header's rule:
      // the last one's cone is the other three, the first one's is nothing.
      size_t released = 99;
      CHECK(exg_tiled_volume_release_except(vol, tiles + 3 * (count - 1), 1, &released) == EXG_OK);
      CHECK(released == 0);
      CHECK(exg_tiled_volume_release_except(vol, tiles, 1, &released) == EXG_OK);
      CHECK(released == 3);
      CHECK(exg_tiled_volume_release_except(vol, nullptr, 0, &released) == EXG_OK);
      CHECK(released == 1);
      CHECK(exg_tiled_volume_release_except(vol, nullptr, 1, &released) == EXG_ERROR_NULL_POINTER);
      CHECK(exg_tiled_volume_release_except(nullptr, tiles, 1, nullptr) == EXG_ERROR_NULL_POINTER);
      exg_splats* s = nullptr;  // released tiles come back identically
      REQUIRE(exg_tiled_volume_generate_tile(vol, tiles + 3 * (count - 1), &s) == EXG_OK);
      CHECK(hash_splats(s) == reference[count - 1]);
      exg_splats_destroy(s);
    }
    if (threads == 1) {
      const int32_t nowhere[3] = {40, 40, 40};
      exg_splats* s = nullptr;
      CHECK(exg_tiled_volume_generate_tile(vol, nowhere, &s) == EXG_ERROR_INVALID_ARGUMENT);
      CHECK(s == nullptr);
      CHECK(exg_tiled_volume_generate_tile(vol, nullptr, &s) == EXG_ERROR_NULL_POINTER);
      exg_tiled_desc bad = td;
      bad.struct_size = 4;
      exg_tiled_volume* v2 = nullptr;
      CHECK(exg_tiled_volume_create(ctx, bundle, &bad, &v2) == EXG_ERROR_STRUCT_SIZE);
      bad = td;
      const uint32_t seven = 7;  // a value C may store in the enum field
      std::memcpy(&bad.shape, &seven, sizeof seven);
      CHECK(exg_tiled_volume_create(ctx, bundle, &bad, &v2) == EXG_ERROR_INVALID_ARGUMENT);
      CHECK(host.messages.back().find("unknown shape") != std::string::npos);
      bad = td;
      bad.cell_size = 0;  // the tiny bundle records no physical scale
      CHECK(exg_tiled_volume_create(ctx, bundle, &bad, &v2) == EXG_ERROR_INVALID_ARGUMENT);
      CHECK(host.messages.back().find("physical scale") != std::string::npos);
      bad = td;
      bad.shape = EXG_TILED_BOX;
      bad.box_min[0] = 1, bad.box_max[0] = 0;
      CHECK(exg_tiled_volume_create(ctx, bundle, &bad, &v2) == EXG_ERROR_INVALID_ARGUMENT);
      bad = td;
      bad.flags = 0x80;
      CHECK(exg_tiled_volume_create(ctx, bundle, &bad, &v2) == EXG_ERROR_INVALID_ARGUMENT);
      CHECK(host.messages.back().find("exg_tiled_volume_create") != std::string::npos);
      CHECK(v2 == nullptr);
      // A mesh volume (API 0.6): a 20 x 5 x 20 cm box mesh, solid; bad fills are refused; an API 0.5 desc still works.
      const float lo[3] = {0.005f, 0.002f, 0.005f}, hi[3] = {0.205f, 0.052f, 0.205f};
      std::vector<float> box;
      for (int k = 0; k < 8; ++k) box.insert(box.end(), {k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]});
      const std::vector<uint32_t> faces = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                                           2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
      exg_tiled_desc mesh = td;
      mesh.shape = EXG_TILED_MESH;
      mesh.positions = box.data(), mesh.vertex_count = 8, mesh.indices = faces.data(), mesh.index_count = faces.size();
      mesh.mesh_fill = EXG_MESH_SOLID;
      REQUIRE(exg_tiled_volume_create(ctx, bundle, &mesh, &v2) == EXG_OK);
      const int32_t* mt = nullptr;
      size_t mn = 0;
      REQUIRE(exg_tiled_volume_tiles(v2, &mt, &mn, nullptr) == EXG_OK);
      CHECK(mn == 4);  // 21 x 6 x 21 cells of 1 cm across two 16-cell tiles in x and in z
      exg_tiled_volume_destroy(v2);
      v2 = nullptr;
      const uint32_t five = 5;
      std::memcpy(&mesh.mesh_fill, &five, sizeof five);
      CHECK(exg_tiled_volume_create(ctx, bundle, &mesh, &v2) == EXG_ERROR_INVALID_ARGUMENT);
      CHECK(host.messages.back().find("mesh_fill") != std::string::npos);
      exg_tiled_desc older = td;
      older.struct_size = static_cast<uint32_t>(offsetof(exg_tiled_desc, mesh_fill));
      REQUIRE(exg_tiled_volume_create(ctx, bundle, &older, &v2) == EXG_OK);
      exg_tiled_volume_destroy(v2);
      v2 = nullptr;
      exg_bundle* untrained = nullptr;
      REQUIRE(exg_bundle_load_file(ctx, exg::test::untrained_bundle().c_str(), &untrained) == EXG_OK);
      CHECK(exg_tiled_volume_create(ctx, untrained, &td, &v2) == EXG_ERROR_UNTRAINED_BUNDLE);
      exg_bundle_destroy(untrained);
    }
    exg_tiled_volume_destroy(vol);
    exg_bundle_destroy(bundle);
    exg_context_destroy(ctx);
    CHECK(host.live_allocations == 0);
  }
}

TEST_CASE("C API: bundle info gives the physical scale a bundle records") {
  Host host;
  const exg_context_desc cd = make_desc(host);
  exg_context* ctx = nullptr;
  REQUIRE(exg_context_create(&cd, &ctx) == EXG_OK);
  exg_bundle* scaled = nullptr;
  REQUIRE(exg_bundle_load_file(ctx, exg::test::tiny_scaled_bundle().c_str(), &scaled) == EXG_OK);
  exg_bundle_info info;
  std::memset(&info, 0, sizeof info);
  info.struct_size = sizeof info;
  REQUIRE(exg_bundle_get_info(scaled, &info) == EXG_OK);
  // 0.4 m a capture unit: a coarse cell is 0.4 m times the canonical region in units over the resolution, a few cm.
  CHECK(info.coarse_cell_metres > 0.005);
  CHECK(info.coarse_cell_metres < 0.1);
  exg_bundle_destroy(scaled);
  exg_context_destroy(ctx);
  CHECK(host.live_allocations == 0);
}
