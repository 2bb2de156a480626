// Interactive mode: a GLFW window with orbit and fly cameras (see README for
// keys). Built when GLFW is found; otherwise it reports that it is missing.
#pragma once

#include <excellgen/excellgen.h>

#include <string>
#include <vector>

#include "generation.h"
#include "level.h"
#include "screenshot.h"
#include "streaming.h"

namespace host {

int run_window(exg_context* ctx, level::Level& lvl, const std::string& level_path, const std::string& save_path,
               Generator& generator, std::vector<VolumeResult>& results,
               GenerationOptions options, const float centre[3], const float camera[3], const Detail& detail,
               const StreamOptions& streaming);

}  // namespace host
