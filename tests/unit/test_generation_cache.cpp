// The generation cache: a hit gives the bytes a fresh generation gives (any
// placement, any thread count); a changed bundle, seed or parameter misses;
// damaged, truncated and foreign entries are detected, reported once and
// regenerated; the host's own storage works like a folder; the budget still
// applies to hits.
#include <doctest/doctest.h>

#include <excellgen/excellgen.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <dirent.h>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "generate/generation_cache.h"
#include "support/run_cli.h"
#include "support/splat_hash.h"
#include "support/tiled_desc.h"
#include "support/trained_bundle.h"
#include "util/thread_pool.h"

namespace {

struct Log {
  std::mutex mutex;
  std::vector<uint32_t> ids;
  std::vector<std::string> messages;
  size_t count(exg_message_id id) {
    std::lock_guard<std::mutex> lock(mutex);
    size_t n = 0;
    for (uint32_t i : ids) n += i == static_cast<uint32_t>(id);
    return n;
  }
  void clear() {
    std::lock_guard<std::mutex> lock(mutex);
    ids.clear();
    messages.clear();
  }
};

void log_to(void* user, exg_log_level, uint32_t id, const char* message) {
  Log& l = *static_cast<Log*>(user);
  std::lock_guard<std::mutex> lock(l.mutex);
  l.ids.push_back(id);
  l.messages.push_back(message);
}
void pool_for(void* user, uint32_t count, exg_task_fn task, void* data) {
  static_cast<exg::ThreadPool*>(user)->run(count, task, data);
}

exg_context* make_context(Log& log, exg::ThreadPool* pool) {
  exg_context_desc d;
  std::memset(&d, 0, sizeof d);
  d.struct_size = sizeof d;
  d.api_version = EXG_API_VERSION;
  d.logger = {log_to, &log};
  if (pool) d.parallel = {pool_for, pool, static_cast<uint32_t>(pool->threads())};
  exg_context* ctx = nullptr;
  REQUIRE(exg_context_create(&d, &ctx) == EXG_OK);
  return ctx;
}

exg_result set_folder(exg_context* ctx, const std::string& folder) {
  exg_cache_desc c;
  std::memset(&c, 0, sizeof c);
  c.struct_size = sizeof c;
  c.folder = folder.c_str();
  return exg_context_set_cache(ctx, &c);
}

struct Request {
  uint64_t seed = 3;
  float translate = 0, scale = 1;
  uint32_t iterations = 3;
  size_t budget = 0;
};

// The hash of a generated box's splats (0 with the result code when it fails).
uint32_t g_last_from_cache = 0;  // exg_generate_stats.from_cache of the last generate() below

uint64_t generate(exg_context* ctx, exg_bundle* b, const Request& q, exg_result* result = nullptr) {
  const float centre[3] = {0, -0.2f, 0}, half[3] = {0.3f, 0.3f, 0.3f};
  exg_conditioning* c = nullptr;
  REQUIRE(exg_conditioning_from_box(ctx, b, centre, half, nullptr, &c) == EXG_OK);
  exg_generate_desc g;
  std::memset(&g, 0, sizeof g);
  g.struct_size = sizeof g;
  g.conditioning = c;
  g.seed = q.seed;
  g.search = EXG_SEARCH_FAST;
  g.patch_iterations = q.iterations;
  g.patch_vote_iterations = std::min(q.iterations, 2u);
  g.placement.translation[0] = q.translate;
  g.placement.scale = q.scale;
  g.memory_budget_bytes = q.budget;
  exg_splats* s = nullptr;
  const exg_result r = exg_generate(ctx, b, &g, &s);
  if (result) *result = r;
  const uint64_t h = r == EXG_OK ? exg::test::hash_splats(s) : 0;
  exg_generate_stats st;
  std::memset(&st, 0, sizeof st);
  st.struct_size = sizeof st;
  g_last_from_cache = r == EXG_OK && exg_splats_stats(s, &st) == EXG_OK ? st.from_cache : 99;
  exg_splats_destroy(s);
  exg_conditioning_destroy(c);
  return h;
}

std::vector<std::string> entries_in(const std::string& folder) {
  std::vector<std::string> out;
  DIR* d = opendir(folder.c_str());
  while (const dirent* e = d ? readdir(d) : nullptr) {
    const std::string n = e->d_name;
    if (n.size() > 5 && n.compare(n.size() - 5, 5, ".exgc") == 0) out.push_back(folder + "/" + n);
  }
  if (d) closedir(d);
  return out;
}

std::vector<char> bytes_of(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<char>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}
void put(const std::string& path, const std::vector<char>& b) {
  std::ofstream(path, std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
}

std::string temp_folder() {
  char tmpl[] = "/tmp/exg_cache_XXXXXX";
  REQUIRE(mkdtemp(tmpl) != nullptr);
  return tmpl;
}

}  // namespace

TEST_CASE("generation cache: hits give a fresh generation's bytes; changed inputs miss; damaged entries regenerate") {
  Log log;
  exg::ThreadPool pool(2);
  exg_context* plain = make_context(log, nullptr);
  exg_context* cached = make_context(log, nullptr);
  exg_context* cached2 = make_context(log, &pool);
  const std::string folder = temp_folder();
  REQUIRE(set_folder(cached, folder) == EXG_OK);
  REQUIRE(set_folder(cached2, folder) == EXG_OK);
  exg_bundle *b = nullptr, *b_plain = nullptr, *other = nullptr;
  REQUIRE(exg_bundle_load_file(cached, exg::test::tiny_trained_bundle().c_str(), &b) == EXG_OK);
  REQUIRE(exg_bundle_load_file(plain, exg::test::tiny_trained_bundle().c_str(), &b_plain) == EXG_OK);
  const std::string golden = std::string(EXG_SOURCE_DIR) + "/tests/data/golden/plant2000_v1.1.exgb";
  REQUIRE(exg_bundle_load_file(cached, golden.c_str(), &other) == EXG_OK);

  const Request base;
  const uint64_t fresh = generate(plain, b_plain, base);
  REQUIRE(fresh != 0);
  log.clear();
  CHECK(generate(cached, b, base) == fresh);  // miss: generated and stored
  CHECK(log.count(EXG_MSG_GENERATED) == 1);
  CHECK(log.count(EXG_MSG_CACHE_HIT) == 0);
  CHECK(g_last_from_cache == 0);
  REQUIRE(entries_in(folder).size() == 1);
  log.clear();
  CHECK(generate(cached, b, base) == fresh);  // hit
  CHECK(log.count(EXG_MSG_CACHE_HIT) == 1);
  CHECK(g_last_from_cache == 1);  // the stats say so too
  CHECK(log.count(EXG_MSG_GENERATED) == 0);
  CHECK(generate(cached2, b, base) == fresh);  // another context, 2 threads: the same entry, the same bytes

  // Another placement: the same entry, placed as a fresh generation would be.
  Request moved = base;
  moved.translate = 5;
  moved.scale = 2;
  log.clear();
  CHECK(generate(cached, b, moved) == generate(plain, b_plain, moved));
  CHECK(log.count(EXG_MSG_CACHE_HIT) == 1);
  CHECK(entries_in(folder).size() == 1);

  // A changed seed, parameter or bundle misses.
  Request seed4 = base, more = base;
  seed4.seed = 4;
  more.iterations = 4;
  log.clear();
  CHECK(generate(cached, b, seed4) == generate(plain, b_plain, seed4));
  CHECK(generate(cached, b, more) == generate(plain, b_plain, more));
  CHECK(generate(cached, other, base) != 0);
  CHECK(log.count(EXG_MSG_CACHE_HIT) == 0);
  CHECK(entries_in(folder).size() == 4);

  // The budget applies to hits.
  Request tight = base;
  tight.budget = 4096;
  exg_result r;
  CHECK(generate(cached, b, tight, &r) == 0);
  CHECK(r == EXG_ERROR_OVER_BUDGET);

  // Damaged entries: flipped, truncated, emptied, another key's bytes. Each is
  // reported once, regenerated with the same bytes, and stored whole again.
  const std::string lone = temp_folder();  // a folder holding the base request's entry alone
  REQUIRE(set_folder(cached, lone) == EXG_OK);
  CHECK(generate(cached, b, base) == fresh);
  REQUIRE(entries_in(lone).size() == 1);
  const std::string entry = entries_in(lone)[0];
  const std::vector<char> good = bytes_of(entry);
  std::vector<char> foreign;
  for (const std::string& e : entries_in(folder))
    if (bytes_of(e) != good) foreign = bytes_of(e);
  REQUIRE(!foreign.empty());
  std::vector<char> flipped = good, truncated(good.begin(), good.begin() + static_cast<long>(good.size() - 7));
  flipped[good.size() - 3] ^= 0x01;
  const std::vector<char> header_only(good.begin(), good.begin() + 20);
  for (const std::vector<char>& damage : {flipped, truncated, std::vector<char>(), header_only, foreign}) {
    put(entry, damage);
    log.clear();
    CHECK(generate(cached, b, base) == fresh);
    CHECK(log.count(EXG_MSG_CACHE_PROBLEM) == 1);
    CHECK(bytes_of(entry) == good);
    log.clear();
    CHECK(generate(cached, b, base) == fresh);
    CHECK(log.count(EXG_MSG_CACHE_HIT) == 1);
    CHECK(log.count(EXG_MSG_CACHE_PROBLEM) == 0);
  }
  std::system(("rm -rf '" + lone + "'").c_str());

  // Bad settings.
  CHECK(set_folder(cached, folder + "/no/such/folder") == EXG_ERROR_INVALID_ARGUMENT);
  exg_cache_desc c;
  std::memset(&c, 0, sizeof c);
  c.struct_size = sizeof c;
  CHECK(exg_context_set_cache(cached, &c) == EXG_ERROR_INVALID_ARGUMENT);
  c.struct_size = 4;
  CHECK(exg_context_set_cache(cached, &c) == EXG_ERROR_STRUCT_SIZE);
  CHECK(exg_context_set_cache(nullptr, &c) == EXG_ERROR_NULL_POINTER);
  CHECK(exg_context_set_cache(cached, nullptr) == EXG_OK);  // off again
  exg_bundle_destroy(b);
  exg_bundle_destroy(b_plain);
  exg_bundle_destroy(other);
  exg_context_destroy(plain);
  exg_context_destroy(cached);
  exg_context_destroy(cached2);
  std::system(("rm -rf '" + folder + "'").c_str());
}

namespace {

struct HostStorage {
  std::mutex mutex;
  std::map<std::string, std::vector<char>> entries;
  int writes = 0;
};
size_t host_read(void* user, const char* name, void* buffer, size_t capacity) {
  HostStorage& s = *static_cast<HostStorage*>(user);
  std::lock_guard<std::mutex> lock(s.mutex);
  auto it = s.entries.find(name);
  if (it == s.entries.end()) return 0;
  if (buffer && capacity) std::memcpy(buffer, it->second.data(), std::min(capacity, it->second.size()));
  return it->second.size();
}
int host_write(void* user, const char* name, const void* bytes, size_t size) {
  HostStorage& s = *static_cast<HostStorage*>(user);
  std::lock_guard<std::mutex> lock(s.mutex);
  s.entries[name].assign(static_cast<const char*>(bytes), static_cast<const char*>(bytes) + size);
  ++s.writes;
  return 1;
}

}  // namespace

TEST_CASE("generation cache: the host's own storage through callbacks") {
  Log log;
  exg_context* plain = make_context(log, nullptr);
  exg_context* ctx = make_context(log, nullptr);
  HostStorage storage;
  exg_cache_desc c;
  std::memset(&c, 0, sizeof c);
  c.struct_size = sizeof c;
  c.read = host_read;
  c.write = host_write;
  c.user = &storage;
  REQUIRE(exg_context_set_cache(ctx, &c) == EXG_OK);
  exg_bundle *b = nullptr, *bp = nullptr;
  REQUIRE(exg_bundle_load_file(ctx, exg::test::tiny_trained_bundle().c_str(), &b) == EXG_OK);
  REQUIRE(exg_bundle_load_file(plain, exg::test::tiny_trained_bundle().c_str(), &bp) == EXG_OK);
  const uint64_t fresh = generate(plain, bp, Request());
  CHECK(generate(ctx, b, Request()) == fresh);
  CHECK(storage.writes == 1);
  REQUIRE(storage.entries.size() == 1);
  CHECK(storage.entries.begin()->first.size() == 32);
  log.clear();
  CHECK(generate(ctx, b, Request()) == fresh);
  CHECK(log.count(EXG_MSG_CACHE_HIT) == 1);
  CHECK(storage.writes == 1);
  exg_bundle_destroy(b);
  exg_bundle_destroy(bp);
  exg_context_destroy(ctx);
  exg_context_destroy(plain);
}

TEST_CASE("generation cache: every truncation and byte flip of an entry is refused with a reason") {
  exg::GaussianScene s;
  s.sh_degree = 1;
  for (int i = 0; i < 5; ++i) {
    for (int k = 0; k < 3; ++k) s.positions.push_back(0.1f * static_cast<float>(i + k)), s.log_scales.push_back(-3.0f);
    s.rotations.insert(s.rotations.end(), {1, 0, 0, 0});
    s.opacity_logits.push_back(0.5f * static_cast<float>(i));
    for (int k = 0; k < 12; ++k) s.sh.push_back(0.01f * static_cast<float>(k - i));
  }
  const exg::CacheKey key{0x1234, 0x5678};
  const std::vector<uint8_t> bytes = exg::encode_cache_entry(key, s);
  exg::GaussianScene back;
  REQUIRE(exg::decode_cache_entry(key, bytes, back).ok());
  CHECK(back.positions == s.positions);
  CHECK(back.sh == s.sh);
  CHECK(back.sh_degree == 1);
  CHECK(!exg::decode_cache_entry(exg::CacheKey{0x1234, 0x5679}, bytes, back).ok());
  size_t refused = 0;
  for (size_t n = 0; n < bytes.size(); ++n) {
    const exg::Status st = exg::decode_cache_entry(key, std::vector<uint8_t>(bytes.begin(), bytes.begin() + static_cast<long>(n)), back);
    refused += !st.ok() && st.message().find("cache entry") != std::string::npos;
  }
  CHECK(refused == bytes.size());
  refused = 0;
  for (size_t i = 0; i < bytes.size(); ++i) {
    std::vector<uint8_t> flipped = bytes;
    flipped[i] ^= 0x08;
    refused += !exg::decode_cache_entry(key, flipped, back).ok();
  }
  CHECK(refused == bytes.size());
}

TEST_CASE("generation cache: excellgen generate --cache stores, then hits with the same file bytes") {
  const std::string folder = temp_folder();
  const std::string common = "generate " + exg::test::tiny_trained_bundle() + " --volume box:-0.3,-0.5,-0.3,0.3,0.1,0.3 --seed 2 --fast --threads 2";
  exg::test::RunResult r = exg::test::run_cli(common + " --out " + folder + "/plain.ply");
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  r = exg::test::run_cli(common + " --cache " + folder + "/c --out " + folder + "/first.ply");
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  CHECK(r.out.find("cache: miss, stored") != std::string::npos);
  r = exg::test::run_cli(common + " --cache " + folder + "/c --out " + folder + "/second.ply --translate 1,2,3");
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  CHECK(r.out.find("cache: hit") != std::string::npos);
  r = exg::test::run_cli(common + " --out " + folder + "/plain_moved.ply --translate 1,2,3");
  REQUIRE(r.exit_code == 0);
  CHECK(bytes_of(folder + "/first.ply") == bytes_of(folder + "/plain.ply"));
  CHECK(bytes_of(folder + "/second.ply") == bytes_of(folder + "/plain_moved.ply"));
  r = exg::test::run_cli(common + " --cache /dev/null --out " + folder + "/x.ply");
  CHECK(r.exit_code != 0);
  CHECK(r.out.find("--cache /dev/null: not a folder") != std::string::npos);
  std::system(("rm -rf '" + folder + "'").c_str());
}

// Whether a logged message holds `text`.
static bool logged(Log& log, const std::string& text) {
  std::lock_guard<std::mutex> lock(log.mutex);
  for (const std::string& m : log.messages)
    if (m.find(text) != std::string::npos) return true;
  return false;
}

// A tiled volume's tile list.
static const int32_t* ptiles_of(exg_tiled_volume* v) {
  const int32_t* tiles = nullptr;
  size_t count = 0;
  REQUIRE(exg_tiled_volume_tiles(v, &tiles, &count, nullptr) == EXG_OK);
  return tiles;
}

TEST_CASE("generation cache: tiles of exemplar-scale volumes hit with a fresh generation's bytes; other seeds and lattices miss; damaged entries regenerate") {
  // Four tiles of the tiny bundle (16-cell tiles) around a corner; 1 cm cells.
  auto slab = [](int32_t extra) {
    std::vector<int32_t> cells = exg::test::box_cells(11, 21, 0, 2, 11, 21);
    if (extra) cells.insert(cells.end(), {extra, 0, extra});  // one more cell, far from the rest
    return cells;
  };
  const std::vector<int32_t> cells = slab(0), grown = slab(60);  // grown: one more cell, far from the rest
  auto desc = exg::test::tiled_cells_desc;
  Log log;
  exg::ThreadPool pool(2);
  exg_context* ctx = make_context(log, &pool);
  const std::string folder = temp_folder();
  REQUIRE(set_folder(ctx, folder) == EXG_OK);
  exg_bundle* b = nullptr;
  REQUIRE(exg_bundle_load_file(ctx, exg::test::tiny_trained_bundle().c_str(), &b) == EXG_OK);
  // (hash, from_cache) of a tile of a fresh volume.
  auto tile = [&](const exg_tiled_desc& td, size_t index) {
    exg_tiled_volume* v = nullptr;
    REQUIRE(exg_tiled_volume_create(ctx, b, &td, &v) == EXG_OK);
    const int32_t* tiles = nullptr;
    size_t count = 0;
    REQUIRE(exg_tiled_volume_tiles(v, &tiles, &count, nullptr) == EXG_OK);
    REQUIRE(index < count);
    exg_splats* s = nullptr;
    REQUIRE(exg_tiled_volume_generate_tile(v, tiles + 3 * index, &s) == EXG_OK);
    exg_generate_stats st;
    std::memset(&st, 0, sizeof st);
    st.struct_size = sizeof st;
    REQUIRE(exg_splats_stats(s, &st) == EXG_OK);
    const std::pair<uint64_t, uint32_t> out{exg::test::hash_splats(s), st.from_cache};
    exg_splats_destroy(s);
    exg_tiled_volume_destroy(v);
    return out;
  };
  // Without a cache: the reference bytes of tile 0 (the lowest colour: no cone below it, one
  // generation a request, which keeps this test short under the sanitizers).
  exg_context* plain = make_context(log, &pool);
  exg_bundle* pb = nullptr;
  REQUIRE(exg_bundle_load_file(plain, exg::test::tiny_trained_bundle().c_str(), &pb) == EXG_OK);
  exg_tiled_volume* pv = nullptr;
  const exg_tiled_desc td = desc(cells, 3);
  REQUIRE(exg_tiled_volume_create(plain, pb, &td, &pv) == EXG_OK);
  const int32_t* ptiles = nullptr;
  size_t pcount = 0;
  REQUIRE(exg_tiled_volume_tiles(pv, &ptiles, &pcount, nullptr) == EXG_OK);
  REQUIRE(pcount == 4);
  exg_splats* ps = nullptr;
  REQUIRE(exg_tiled_volume_generate_tile(pv, ptiles, &ps) == EXG_OK);
  const uint64_t reference = exg::test::hash_splats(ps);
  exg_splats_destroy(ps);
  exg_tiled_volume_destroy(pv);
  exg_bundle_destroy(pb);
  exg_context_destroy(plain);

  const auto miss = tile(td, 0);
  CHECK(miss.first == reference);
  CHECK(miss.second == 0);
  CHECK(entries_in(folder).size() == 2);  // its splats and its generator state
  const auto hit = tile(td, 0);
  CHECK(hit.first == reference);
  CHECK(hit.second == 1);
  CHECK(tile(desc(cells, 4), 0).second == 0);   // another seed
  // A tile's key is what it depends on: a cell more far away (a new tile three tiles off) leaves it a
  // hit; a cell more in its window is another tile.
  CHECK(tile(desc(grown, 3), 0).second == 1);
  std::vector<int32_t> near = cells;
  near.insert(near.end(), {12, 5, 12});
  CHECK(tile(desc(near, 3), 0).second == 0);
  CHECK(entries_in(folder).size() == 6);
  // Every entry damaged: reported, regenerated to the same bytes, stored again.
  for (const std::string& e : entries_in(folder)) {
    std::vector<char> bytes = bytes_of(e);
    bytes[bytes.size() / 2] ^= 0x40;
    put(e, bytes);
  }
  log.clear();
  const auto again = tile(td, 0);
  CHECK(again.first == reference);
  CHECK(again.second == 0);
  CHECK(log.count(EXG_MSG_CACHE_PROBLEM) == 2);  // its splats and its state, each reported once
  CHECK(tile(td, 0).second == 1);

  // A cached tile brings its generator state: tile 1 (colour 1) continues tile 0, and with tile 0 read
  // from the cache only tile 1 itself is generated, to the bytes of a volume without a cache.
  exg_context* fresh = make_context(log, &pool);
  exg_bundle* fb = nullptr;
  REQUIRE(exg_bundle_load_file(fresh, exg::test::tiny_trained_bundle().c_str(), &fb) == EXG_OK);
  exg_tiled_volume* fv = nullptr;
  REQUIRE(exg_tiled_volume_create(fresh, fb, &td, &fv) == EXG_OK);
  exg_splats* fs = nullptr;
  REQUIRE(exg_tiled_volume_generate_tile(fv, ptiles_of(fv) + 3, &fs) == EXG_OK);
  const uint64_t reference_1 = exg::test::hash_splats(fs);
  exg_splats_destroy(fs);
  exg_tiled_volume_destroy(fv);
  exg_bundle_destroy(fb);
  exg_context_destroy(fresh);
  exg_tiled_volume* v = nullptr;
  REQUIRE(exg_tiled_volume_create(ctx, b, &td, &v) == EXG_OK);
  exg_splats* s0 = nullptr;
  REQUIRE(exg_tiled_volume_generate_tile(v, ptiles_of(v), &s0) == EXG_OK);  // a hit
  exg_splats_destroy(s0);
  log.clear();
  exg_splats* s1 = nullptr;
  REQUIRE(exg_tiled_volume_generate_tile(v, ptiles_of(v) + 3, &s1) == EXG_OK);
  CHECK(exg::test::hash_splats(s1) == reference_1);
  CHECK_MESSAGE(logged(log, "1 tiles generated for it"), "tile 1 generated more than itself");
  exg_splats_destroy(s1);
  exg_tiled_volume_destroy(v);
  // Dependencies come from the cache too: in a new volume, tile 3 (colour 6) continues tiles 0, 1 and 2;
  // 0 and 1 are stored, so only tile 2 and tile 3 are generated.
  REQUIRE(exg_tiled_volume_create(ctx, b, &td, &v) == EXG_OK);
  log.clear();
  exg_splats* s3 = nullptr;
  REQUIRE(exg_tiled_volume_generate_tile(v, ptiles_of(v) + 9, &s3) == EXG_OK);
  CHECK_MESSAGE(logged(log, "2 tiles generated for it"), "tile 3 did not take tiles 0 and 1 from the cache");
  exg_splats_destroy(s3);
  exg_tiled_volume_destroy(v);
  exg_bundle_destroy(b);
  exg_context_destroy(ctx);
  std::system(("rm -rf '" + folder + "'").c_str());
}
