// Shared by `info` and `render` for .exgb files: detection and a summary.
#pragma once

#include <string>

#include "bundle/bundle.h"

namespace exg::cli {

bool looks_like_bundle(const std::string& path);
void print_bundle_info(const std::string& path, const Bundle& bundle);

}  // namespace exg::cli
