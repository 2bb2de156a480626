// The Vulkan functions the renderer and the headless helper call, loaded through
// the host's vkGetInstanceProcAddr (and vkGetDeviceProcAddr for device
// functions): the runtime never links libvulkan and defines VK_NO_PROTOTYPES.
#pragma once

#include <vulkan/vulkan_core.h>

// Functions loaded with a null instance.
#define EXG_VK_GLOBAL_FUNCTIONS(X) \
  X(vkCreateInstance)              \
  X(vkEnumerateInstanceLayerProperties)

#define EXG_VK_INSTANCE_FUNCTIONS(X)        \
  X(vkDestroyInstance)                      \
  X(vkEnumeratePhysicalDevices)             \
  X(vkGetPhysicalDeviceProperties)          \
  X(vkGetPhysicalDeviceMemoryProperties)    \
  X(vkGetPhysicalDeviceFormatProperties)    \
  X(vkGetPhysicalDeviceQueueFamilyProperties) \
  X(vkCreateDevice)                         \
  X(vkGetDeviceProcAddr)

#define EXG_VK_DEVICE_FUNCTIONS(X)     \
  X(vkDestroyDevice)                   \
  X(vkDeviceWaitIdle)                  \
  X(vkGetDeviceQueue)                  \
  X(vkQueueSubmit)                     \
  X(vkCreateBuffer)                    \
  X(vkDestroyBuffer)                   \
  X(vkGetBufferMemoryRequirements)     \
  X(vkBindBufferMemory)                \
  X(vkCreateImage)                     \
  X(vkDestroyImage)                    \
  X(vkGetImageMemoryRequirements)      \
  X(vkBindImageMemory)                 \
  X(vkCreateImageView)                 \
  X(vkDestroyImageView)                \
  X(vkAllocateMemory)                  \
  X(vkFreeMemory)                      \
  X(vkMapMemory)                       \
  X(vkUnmapMemory)                     \
  X(vkCreateShaderModule)              \
  X(vkDestroyShaderModule)             \
  X(vkCreateDescriptorSetLayout)       \
  X(vkDestroyDescriptorSetLayout)      \
  X(vkCreatePipelineLayout)            \
  X(vkDestroyPipelineLayout)           \
  X(vkCreateComputePipelines)          \
  X(vkCreateGraphicsPipelines)         \
  X(vkDestroyPipeline)                 \
  X(vkCreateDescriptorPool)            \
  X(vkDestroyDescriptorPool)           \
  X(vkAllocateDescriptorSets)          \
  X(vkFreeDescriptorSets)              \
  X(vkUpdateDescriptorSets)            \
  X(vkCreateRenderPass)                \
  X(vkDestroyRenderPass)               \
  X(vkCreateFramebuffer)               \
  X(vkDestroyFramebuffer)              \
  X(vkCreateCommandPool)               \
  X(vkDestroyCommandPool)              \
  X(vkAllocateCommandBuffers)          \
  X(vkBeginCommandBuffer)              \
  X(vkEndCommandBuffer)                \
  X(vkResetCommandBuffer)              \
  X(vkCreateFence)                     \
  X(vkDestroyFence)                    \
  X(vkWaitForFences)                   \
  X(vkResetFences)                     \
  X(vkCreateQueryPool)                 \
  X(vkDestroyQueryPool)                \
  X(vkGetQueryPoolResults)             \
  X(vkCmdResetQueryPool)               \
  X(vkCmdWriteTimestamp)               \
  X(vkCmdBindPipeline)                 \
  X(vkCmdBindDescriptorSets)           \
  X(vkCmdPushConstants)                \
  X(vkCmdDispatch)                     \
  X(vkCmdDraw)                         \
  X(vkCmdSetViewport)                  \
  X(vkCmdSetScissor)                   \
  X(vkCmdPipelineBarrier)              \
  X(vkCmdBeginRenderPass)              \
  X(vkCmdEndRenderPass)                \
  X(vkCmdCopyBuffer)                   \
  X(vkCmdCopyBufferToImage)            \
  X(vkCmdCopyImageToBuffer)            \
  X(vkCmdClearColorImage)              \
  X(vkCmdClearDepthStencilImage)

// Optional device functions (Vulkan 1.3 / VK_KHR_dynamic_rendering): null if absent.
#define EXG_VK_OPTIONAL_DEVICE_FUNCTIONS(X) \
  X(vkCmdBeginRendering)                    \
  X(vkCmdEndRendering)

namespace exg {

struct VkApi {
#define EXG_VK_DECLARE(name) PFN_##name name = nullptr;
  EXG_VK_GLOBAL_FUNCTIONS(EXG_VK_DECLARE)
  EXG_VK_INSTANCE_FUNCTIONS(EXG_VK_DECLARE)
  EXG_VK_DEVICE_FUNCTIONS(EXG_VK_DECLARE)
  EXG_VK_OPTIONAL_DEVICE_FUNCTIONS(EXG_VK_DECLARE)
#undef EXG_VK_DECLARE
  PFN_vkGetInstanceProcAddr get_instance_proc_addr = nullptr;

  // Each returns the name of the first required function that is missing, or null.
  const char* load_global(PFN_vkGetInstanceProcAddr gipa);
  const char* load_instance(VkInstance instance);
  const char* load_device(VkDevice device);
};

// A zeroed Vulkan struct with its sType (aggregate init with only sType trips
// -Wmissing-field-initializers).
template <class T>
T vk_struct(VkStructureType type) {
  T v{};
  v.sType = type;
  return v;
}

// "VK_ERROR_OUT_OF_DEVICE_MEMORY" etc. for error messages.
const char* vk_result_name(VkResult r);

}  // namespace exg
