// exg_context_set_cache: the generation cache in a folder or in the host's own
// storage (generate/generation_cache.h holds the key, the entry format and
// the lookup).
#include <sys/stat.h>

#include "api/api_internal.h"
#include "api/sized_struct.h"

namespace {

class HostCacheStore final : public exg::CacheStore {
 public:
  explicit HostCacheStore(const exg_cache_desc& d) : d_(d) {}
  bool read(const std::string& name, exg::CacheBlob& blob) const override {
    std::vector<uint8_t>& bytes = blob.owned();
    bytes.clear();
    const size_t size = d_.read(d_.user, name.c_str(), nullptr, 0);
    if (size == 0) return false;
    bytes.resize(size);
    // An entry that changed size between the calls is read as what it is now:
    // the checksums decide whether it is whole.
    const size_t got = d_.read(d_.user, name.c_str(), bytes.data(), bytes.size());
    bytes.resize(std::min(got, size));
    return true;
  }
  exg::Status write(const std::string& name, const std::vector<uint8_t>& bytes) const override {
    if (d_.write(d_.user, name.c_str(), bytes.data(), bytes.size()) == 1) return exg::Status();
    return exg::Status(exg::StatusCode::io_error, "generation cache: the host's write callback failed for " + name);
  }

 private:
  exg_cache_desc d_;
};

}  // namespace

extern "C" {

exg_result exg_context_set_cache(exg_context* ctx, const exg_cache_desc* desc) {
  if (!ctx) return EXG_ERROR_NULL_POINTER;
  if (!desc) {
    ctx->cache.reset();
    return EXG_OK;
  }
  if (!exg::api::accepted_size<exg_cache_desc>(desc->struct_size))
    return ctx->fail(EXG_ERROR_STRUCT_SIZE, EXG_MSG_STRUCT_SIZE,
                     exg::api::size_message<exg_cache_desc>("exg_context_set_cache", "desc", "exg_cache_desc",
                                                            desc->struct_size));
  const exg_cache_desc host = exg::api::widen(*desc);
  desc = &host;
  try {
    if (desc->folder) {
      struct stat st;
      if (desc->folder[0] == '\0' || ::stat(desc->folder, &st) != 0 || !S_ISDIR(st.st_mode))
        return ctx->fail(EXG_ERROR_INVALID_ARGUMENT, EXG_MSG_INVALID_ARGUMENT,
                         std::string("exg_context_set_cache: the cache folder \"") + desc->folder +
                             "\" is not an existing folder");
      ctx->cache = std::make_unique<exg::FolderCacheStore>(desc->folder);
    } else {
      if (!desc->read || !desc->write)
        return ctx->fail(EXG_ERROR_INVALID_ARGUMENT, EXG_MSG_INVALID_ARGUMENT,
                         "exg_context_set_cache: give a folder, or both the read and write callbacks");
      ctx->cache = std::make_unique<HostCacheStore>(*desc);
    }
  } catch (const std::bad_alloc&) {
    return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_context_set_cache: out of memory");
  }
  return EXG_OK;
}

}  // extern "C"
