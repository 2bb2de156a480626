// The C API's threading contract (excellgen.h, "Threads"): one context and one
// bundle shared by several generating threads at once, while another thread
// loads, inspects and destroys other bundles of the same context. Every result
// must equal the serial one bit for bit, and every allocation must come back;
// then the same threads through one generation cache folder.
// The ThreadSanitizer build (sdk/scripts/test.sh) runs this test to prove the
// library race-free; in the Release build it checks the results.
#include <doctest/doctest.h>

#include <excellgen/excellgen.h>

#include <atomic>
#include <cstdlib>
#include <unistd.h>
#include <cstring>
#include <fstream>
#include <iterator>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "support/splat_hash.h"
#include "support/trained_bundle.h"
#include "util/thread_pool.h"

namespace {

// A host whose hooks are safe to call from any thread, as the contract asks.
struct SharedHost {
  std::mutex log_mutex;
  std::vector<uint32_t> ids;
  std::atomic<long> live_allocations{0};
  exg::ThreadPool* pool = nullptr;
};

void log_shared(void* user, exg_log_level, uint32_t id, const char*) {
  SharedHost* h = static_cast<SharedHost*>(user);
  std::lock_guard<std::mutex> lock(h->log_mutex);
  h->ids.push_back(id);
}
void* alloc_shared(void* user, size_t size, size_t alignment) {
  static_cast<SharedHost*>(user)->live_allocations.fetch_add(1);
  return std::aligned_alloc(alignment, (size + alignment - 1) / alignment * alignment);
}
void free_shared(void* user, void* p) {
  static_cast<SharedHost*>(user)->live_allocations.fetch_sub(1);
  std::free(p);
}
void parallel_shared(void* user, uint32_t count, exg_task_fn task, void* data) {
  static_cast<SharedHost*>(user)->pool->run(count, task, data);
}

// One generation of a box (fast search keeps the sanitizer build's run short).
uint64_t generate_hash(exg_context* ctx, const exg_bundle* b, uint64_t seed, exg_result& result) {
  const float center[3] = {0, -0.2f, 0}, half[3] = {0.2f, 0.2f, 0.2f};
  exg_conditioning* c = nullptr;
  result = exg_conditioning_from_box(ctx, b, center, half, nullptr, &c);
  if (result != EXG_OK) return 0;
  exg_generate_desc g;
  std::memset(&g, 0, sizeof g);
  g.struct_size = sizeof g;
  g.conditioning = c;
  g.seed = seed;
  g.search = EXG_SEARCH_FAST;
  g.patch_iterations = 3;
  g.patch_vote_iterations = 2;
  exg_splats* s = nullptr;
  result = exg_generate(ctx, b, &g, &s);
  const uint64_t h = result == EXG_OK ? exg::test::hash_splats(s) : 0;
  exg_splats_destroy(s);
  exg_conditioning_destroy(c);
  return h;
}

}  // namespace

TEST_CASE("concurrency: 4 threads generate from one shared bundle while another loads and destroys bundles") {
  exg::ThreadPool pool(2);
  SharedHost host;
  host.pool = &pool;
  exg_context_desc d;
  std::memset(&d, 0, sizeof d);
  d.struct_size = sizeof d;
  d.api_version = EXG_API_VERSION;
  d.logger = {log_shared, &host};
  d.allocator = {alloc_shared, free_shared, &host};
  d.parallel = {parallel_shared, &host, static_cast<uint32_t>(pool.threads())};
  exg_context* ctx = nullptr;
  REQUIRE(exg_context_create(&d, &ctx) == EXG_OK);
  const std::string path = exg::test::tiny_trained_bundle();
  std::ifstream f(path, std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  REQUIRE(bytes.size() > 1000);
  exg_bundle* shared = nullptr;
  REQUIRE(exg_bundle_load_file(ctx, path.c_str(), &shared) == EXG_OK);

  constexpr int kGenerators = 4, kRounds = 2;
  uint64_t serial[kGenerators];
  for (int t = 0; t < kGenerators; ++t) {
    exg_result r;
    serial[t] = generate_hash(ctx, shared, static_cast<uint64_t>(t + 1), r);
    REQUIRE(r == EXG_OK);
  }
  CHECK(serial[0] != serial[1]);  // the seed matters, so equal hashes below mean equal results

  std::atomic<bool> generating{true};
  std::atomic<int> loads{0}, load_failures{0};
  std::vector<uint64_t> got(kGenerators * kRounds, 0);
  std::vector<exg_result> results(kGenerators * kRounds, EXG_ERROR_INTERNAL);
  std::thread loader([&] {
    // Loads from file, copied and zero-copy memory, reads the info, destroys;
    // also a refused load (truncated bytes) so the failure path runs concurrently too.
    while (generating.load() || loads.load() < 3) {
      exg_bundle* b = nullptr;
      const int kind = loads.load() % 3;
      exg_result r = kind == 0   ? exg_bundle_load_file(ctx, path.c_str(), &b)
                     : kind == 1 ? exg_bundle_load_memory(ctx, bytes.data(), bytes.size(), EXG_BUNDLE_LOAD_COPY, &b)
                                 : exg_bundle_load_memory(ctx, bytes.data(), bytes.size() / 3, EXG_BUNDLE_LOAD_COPY, &b);
      if (kind == 2) {
        if (r != EXG_ERROR_MALFORMED) load_failures.fetch_add(1);
      } else if (r != EXG_OK) {
        load_failures.fetch_add(1);
      } else {
        exg_bundle_info info;
        std::memset(&info, 0, sizeof info);
        info.struct_size = sizeof info;
        if (exg_bundle_get_info(b, &info) != EXG_OK || info.trained != 1) load_failures.fetch_add(1);
      }
      exg_bundle_destroy(b);
      loads.fetch_add(1);
    }
  });
  std::vector<std::thread> generators;
  for (int t = 0; t < kGenerators; ++t)
    generators.emplace_back([&, t] {
      for (int round = 0; round < kRounds; ++round) {
        const size_t slot = static_cast<size_t>(t * kRounds + round);
        got[slot] = generate_hash(ctx, shared, static_cast<uint64_t>(t + 1), results[slot]);
      }
    });
  for (std::thread& g : generators) g.join();
  generating.store(false);
  loader.join();

  for (int t = 0; t < kGenerators; ++t)
    for (int round = 0; round < kRounds; ++round) {
      const size_t slot = static_cast<size_t>(t * kRounds + round);
      CHECK(results[slot] == EXG_OK);
      CHECK(got[slot] == serial[t]);
    }
  MESSAGE("bundle loads beside the generations: " << loads.load());
  CHECK(loads.load() >= 3);
  CHECK(load_failures.load() == 0);

  // The same through a generation cache folder: the threads race to store the
  // same entries (each an atomic rename) and then read them.
  char folder[] = "/tmp/exg_concurrency_cache_XXXXXX";
  REQUIRE(mkdtemp(folder) != nullptr);
  exg_cache_desc cache;
  std::memset(&cache, 0, sizeof cache);
  cache.struct_size = sizeof cache;
  cache.folder = folder;
  REQUIRE(exg_context_set_cache(ctx, &cache) == EXG_OK);
  std::vector<std::thread> cached;
  for (int t = 0; t < kGenerators; ++t)
    cached.emplace_back([&, t] {
      for (int round = 0; round < kRounds; ++round) {
        const size_t slot = static_cast<size_t>(t * kRounds + round);
        got[slot] = generate_hash(ctx, shared, static_cast<uint64_t>(t % 2 + 1), results[slot]);
      }
    });
  for (std::thread& g : cached) g.join();
  for (int t = 0; t < kGenerators; ++t)
    for (int round = 0; round < kRounds; ++round) {
      const size_t slot = static_cast<size_t>(t * kRounds + round);
      CHECK(results[slot] == EXG_OK);
      CHECK(got[slot] == serial[t % 2]);
    }
  REQUIRE(exg_context_set_cache(ctx, nullptr) == EXG_OK);
  std::system((std::string("rm -rf '") + folder + "'").c_str());
  exg_bundle_destroy(shared);
  exg_context_destroy(ctx);
  CHECK(host.live_allocations.load() == 0);
}
