// Interactive mode placeholder for builds without GLFW: says so clearly.
#include <cstdio>

#include "window.h"

namespace host {

int run_window(exg_context*, level::Level&, const std::string&, const std::string&, Generator&, std::vector<VolumeResult>&, GenerationOptions, const float*,
               const float*, const Detail&,
               const StreamOptions&) {
  std::fprintf(stderr, "sample_host: this build has no window support (GLFW not found); use --screenshot OUT.png\n");
  return 1;
}

}  // namespace host
