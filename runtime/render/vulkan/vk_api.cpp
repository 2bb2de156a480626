#include "render/vulkan/vk_api.h"

namespace exg {

const char* VkApi::load_global(PFN_vkGetInstanceProcAddr gipa) {
  get_instance_proc_addr = gipa;
  if (gipa == nullptr) return "vkGetInstanceProcAddr";
#define EXG_VK_LOAD(name)                                                              \
  name = reinterpret_cast<PFN_##name>(gipa(VK_NULL_HANDLE, #name));                   \
  if (name == nullptr) return #name;
  EXG_VK_GLOBAL_FUNCTIONS(EXG_VK_LOAD)
#undef EXG_VK_LOAD
  return nullptr;
}

const char* VkApi::load_instance(VkInstance instance) {
  if (get_instance_proc_addr == nullptr) return "vkGetInstanceProcAddr";
#define EXG_VK_LOAD(name)                                                              \
  name = reinterpret_cast<PFN_##name>(get_instance_proc_addr(instance, #name));       \
  if (name == nullptr) return #name;
  EXG_VK_INSTANCE_FUNCTIONS(EXG_VK_LOAD)
#undef EXG_VK_LOAD
  return nullptr;
}

const char* VkApi::load_device(VkDevice device) {
  if (vkGetDeviceProcAddr == nullptr) return "vkGetDeviceProcAddr";
#define EXG_VK_LOAD(name)                                                              \
  name = reinterpret_cast<PFN_##name>(vkGetDeviceProcAddr(device, #name));            \
  if (name == nullptr) return #name;
  EXG_VK_DEVICE_FUNCTIONS(EXG_VK_LOAD)
#undef EXG_VK_LOAD
#define EXG_VK_LOAD_OPTIONAL(name) name = reinterpret_cast<PFN_##name>(vkGetDeviceProcAddr(device, #name));
  EXG_VK_OPTIONAL_DEVICE_FUNCTIONS(EXG_VK_LOAD_OPTIONAL)
#undef EXG_VK_LOAD_OPTIONAL
  if (vkCmdBeginRendering == nullptr) {
    vkCmdBeginRendering = reinterpret_cast<PFN_vkCmdBeginRendering>(vkGetDeviceProcAddr(device, "vkCmdBeginRenderingKHR"));
    vkCmdEndRendering = reinterpret_cast<PFN_vkCmdEndRendering>(vkGetDeviceProcAddr(device, "vkCmdEndRenderingKHR"));
  }
  return nullptr;
}

const char* vk_result_name(VkResult r) {
  switch (r) {
    case VK_SUCCESS: return "VK_SUCCESS";
    case VK_NOT_READY: return "VK_NOT_READY";
    case VK_TIMEOUT: return "VK_TIMEOUT";
    case VK_ERROR_OUT_OF_HOST_MEMORY: return "VK_ERROR_OUT_OF_HOST_MEMORY";
    case VK_ERROR_OUT_OF_DEVICE_MEMORY: return "VK_ERROR_OUT_OF_DEVICE_MEMORY";
    case VK_ERROR_INITIALIZATION_FAILED: return "VK_ERROR_INITIALIZATION_FAILED";
    case VK_ERROR_DEVICE_LOST: return "VK_ERROR_DEVICE_LOST";
    case VK_ERROR_LAYER_NOT_PRESENT: return "VK_ERROR_LAYER_NOT_PRESENT";
    case VK_ERROR_EXTENSION_NOT_PRESENT: return "VK_ERROR_EXTENSION_NOT_PRESENT";
    case VK_ERROR_FEATURE_NOT_PRESENT: return "VK_ERROR_FEATURE_NOT_PRESENT";
    case VK_ERROR_INCOMPATIBLE_DRIVER: return "VK_ERROR_INCOMPATIBLE_DRIVER";
    case VK_ERROR_FORMAT_NOT_SUPPORTED: return "VK_ERROR_FORMAT_NOT_SUPPORTED";
    default: return "VkResult error";
  }
}

}  // namespace exg
