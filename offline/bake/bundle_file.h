// The baker's bundle output: contents serialised by the bundle writer
// (runtime/bundle/write) and written atomically.
#pragma once

#include <string>

#include "bundle/write/bundle_writer.h"
#include "core/status.h"

namespace exg {

// Atomic write (temporary file, then rename).
Status write_bundle_file(const BundleContents& contents, const std::string& path);

}  // namespace exg
