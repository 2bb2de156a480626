#include "bake/bundle_file.h"

#include "util/file.h"

namespace exg {

Status write_bundle_file(const BundleContents& contents, const std::string& path) {
  const std::vector<uint8_t> bytes = serialize_bundle(contents);
  return write_file_atomic(path, bytes.data(), bytes.size());
}

}  // namespace exg
