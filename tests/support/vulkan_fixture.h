// Shared by the Vulkan tests and the benchmark: forces lavapipe (unless the
// caller's environment already picks a driver), creates the headless helper and
// compares its RGBA8 output with the CPU reference.
#pragma once

#include <dlfcn.h>
#include <vulkan/vulkan.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "image/png.h"
#include "reference/raster/cpu_rasterizer.h"
#include "reference/headless/headless.h"

namespace exg::test {

inline void prefer_lavapipe() {
  // Tests must give the same pictures on every machine: the software driver.
  setenv("VK_DRIVER_FILES", "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json", 0);
  // Keep the driver mapped after vkDestroyInstance unloads it: Mesa/LLVM keep
  // process-lifetime allocations reachable only from the driver's globals, which
  // LeakSanitizer reports as leaks from an "<unknown module>" once it is gone.
  static void* const pinned = dlopen("libvulkan_lvp.so", RTLD_NOW | RTLD_NODELETE);
  (void)pinned;
}

// Creates the helper; false (and a reason) only when no Vulkan device exists at all.
inline Status create_headless(VulkanHeadless& h, HeadlessDesc desc = {}) {
  prefer_lavapipe();
  desc.get_instance_proc_addr = vkGetInstanceProcAddr;
  return h.create(desc);
}

inline bool no_vulkan_device(const Status& st) {
  return st.code() == StatusCode::unsupported && st.message().find("no Vulkan") != std::string::npos;
}

// The reference image in RGBA8 (the GPU target's format).
inline std::vector<uint8_t> to_rgba8(const Image& img) {
  std::vector<uint8_t> out(img.rgba.size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = to_unorm8(img.rgba[i]);
  return out;
}

// PSNR in dB over the selected channels (mask of RGBA bits) of the pixels where
// `keep` is null or nonzero; 99 for identical images.
inline double psnr_rgba8(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b, unsigned channels = 0xf,
                         const std::vector<uint8_t>* keep = nullptr) {
  double sum = 0;
  size_t n = 0;
  for (size_t p = 0; p * 4 < a.size() && p * 4 < b.size(); ++p) {
    if (keep != nullptr && (*keep)[p] == 0) continue;
    for (unsigned c = 0; c < 4; ++c) {
      if ((channels & (1u << c)) == 0) continue;
      const double d = static_cast<double>(a[4 * p + c]) - static_cast<double>(b[4 * p + c]);
      sum += d * d;
      ++n;
    }
  }
  if (n == 0 || sum == 0) return 99.0;
  return 10.0 * std::log10(255.0 * 255.0 / (sum / static_cast<double>(n)));
}

}  // namespace exg::test
