// Interactive mode: GLFW window + swapchain owned by the host; the SDK's renderer
// records into the host's command buffers inside the host's render pass.
// Mouse drag orbits, wheel zooms, F toggles a fly camera (WASD + QE, drag looks),
// R regenerates every volume with new seeds, 1..9 regenerate one volume, V shows
// the conditioning voxels, Esc quits. The title bar shows the timings.
// B toggles the brush: a click adds (left) or removes (right) the coarse cells
// within the radius ([ and ]) of the cell under the cursor in the selected
// volume (Tab), which regenerates; Ctrl+S saves the edited cells into a copy
// of the level (--save-level, default NAME.edited.gltf beside it).
// Exemplar-scale volumes stream their tiles around the view's focus: a host
// thread generates one tile at a time while frames go on; the render thread
// shows what it finished (at most one tile a frame) and drops what fell out.
// EXG_HOST_FRAMES=N renders N frames and exits (smoke tests under Xvfb);
// EXG_HOST_INPUT="F:ACTION ..." replays input at frame F (tab, brush, voxels,
// save, left@X,Y and right@X,Y clicks in window pixels) for those tests.
#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>

#include <excellgen/excellgen_vulkan.h>

#include <chrono>
#include <cmath>
#include <sstream>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "edit_session.h"
#include "stream_worker.h"
#include "level_streams.h"
#include "mesh_pass.h"
#include "screenshot.h"
#include "window.h"

namespace host {
namespace {

constexpr uint32_t kFrames = 2;

struct Vk {
  VkInstance instance = VK_NULL_HANDLE;
  VkSurfaceKHR surface = VK_NULL_HANDLE;
  VkPhysicalDevice physical = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  uint32_t family = 0;
  VkQueue queue = VK_NULL_HANDLE;
  VkSwapchainKHR swapchain = VK_NULL_HANDLE;
  VkFormat format = VK_FORMAT_B8G8R8A8_UNORM;
  VkExtent2D extent{};
  std::vector<VkImage> images;
  std::vector<VkImageView> views;
  std::vector<VkFramebuffer> framebuffers;
  VkImage depth = VK_NULL_HANDLE;
  VkDeviceMemory depth_memory = VK_NULL_HANDLE;
  VkImageView depth_view = VK_NULL_HANDLE;
  VkRenderPass pass = VK_NULL_HANDLE;
  VkCommandPool pool = VK_NULL_HANDLE;
  VkCommandBuffer cmd[kFrames]{};
  VkFence fence[kFrames]{};
  VkSemaphore acquired[kFrames]{}, rendered[kFrames]{};
};

bool fail(const char* what) {
  std::fprintf(stderr, "sample_host: window: %s\n", what);
  return false;
}

bool create_device(GLFWwindow* window, Vk& vk) {
  uint32_t n = 0;
  const char** ext = glfwGetRequiredInstanceExtensions(&n);
  if (!ext) return fail("GLFW finds no Vulkan surface support");
  VkApplicationInfo app{};
  app.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
  app.pApplicationName = "excellgen sample host";
  app.apiVersion = VK_API_VERSION_1_1;
  VkInstanceCreateInfo ici{};
  ici.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
  ici.pApplicationInfo = &app;
  ici.enabledExtensionCount = n;
  ici.ppEnabledExtensionNames = ext;
  if (vkCreateInstance(&ici, nullptr, &vk.instance) != VK_SUCCESS) return fail("vkCreateInstance");
  if (glfwCreateWindowSurface(vk.instance, window, nullptr, &vk.surface) != VK_SUCCESS) return fail("window surface");
  uint32_t count = 0;
  vkEnumeratePhysicalDevices(vk.instance, &count, nullptr);
  std::vector<VkPhysicalDevice> devices(count);
  vkEnumeratePhysicalDevices(vk.instance, &count, devices.data());
  for (VkPhysicalDevice d : devices) {
    uint32_t qn = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(d, &qn, nullptr);
    std::vector<VkQueueFamilyProperties> q(qn);
    vkGetPhysicalDeviceQueueFamilyProperties(d, &qn, q.data());
    for (uint32_t i = 0; i < qn; ++i) {
      VkBool32 present = VK_FALSE;
      vkGetPhysicalDeviceSurfaceSupportKHR(d, i, vk.surface, &present);
      if (present && (q[i].queueFlags & VK_QUEUE_GRAPHICS_BIT) && (q[i].queueFlags & VK_QUEUE_COMPUTE_BIT)) {
        vk.physical = d, vk.family = i;
        break;
      }
    }
    if (vk.physical) break;
  }
  if (!vk.physical) return fail("no device can present to the window with a graphics + compute queue");
  const float priority = 1.0f;
  VkDeviceQueueCreateInfo qci{};
  qci.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO;
  qci.queueFamilyIndex = vk.family;
  qci.queueCount = 1;
  qci.pQueuePriorities = &priority;
  const char* dext[] = {VK_KHR_SWAPCHAIN_EXTENSION_NAME};
  VkDeviceCreateInfo dci{};
  dci.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO;
  dci.queueCreateInfoCount = 1;
  dci.pQueueCreateInfos = &qci;
  dci.enabledExtensionCount = 1;
  dci.ppEnabledExtensionNames = dext;
  if (vkCreateDevice(vk.physical, &dci, nullptr, &vk.device) != VK_SUCCESS) return fail("vkCreateDevice");
  vkGetDeviceQueue(vk.device, vk.family, 0, &vk.queue);
  return true;
}

bool create_targets(GLFWwindow* window, Vk& vk) {
  VkSurfaceCapabilitiesKHR caps;
  vkGetPhysicalDeviceSurfaceCapabilitiesKHR(vk.physical, vk.surface, &caps);
  int w = 0, h = 0;
  glfwGetFramebufferSize(window, &w, &h);
  vk.extent = caps.currentExtent.width != UINT32_MAX ? caps.currentExtent
                                                      : VkExtent2D{static_cast<uint32_t>(w), static_cast<uint32_t>(h)};
  uint32_t fn = 0;
  vkGetPhysicalDeviceSurfaceFormatsKHR(vk.physical, vk.surface, &fn, nullptr);
  std::vector<VkSurfaceFormatKHR> formats(fn);
  vkGetPhysicalDeviceSurfaceFormatsKHR(vk.physical, vk.surface, &fn, formats.data());
  if (formats.empty()) return fail("the surface has no formats");
  vk.format = formats[0].format;
  VkColorSpaceKHR space = formats[0].colorSpace;
  for (const VkSurfaceFormatKHR& f : formats)
    if (f.format == VK_FORMAT_B8G8R8A8_UNORM || f.format == VK_FORMAT_R8G8B8A8_UNORM) vk.format = f.format, space = f.colorSpace;
  VkSwapchainCreateInfoKHR sci{};
  sci.sType = VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR;
  sci.surface = vk.surface;
  sci.minImageCount = std::max(caps.minImageCount, 2u);
  if (caps.maxImageCount && sci.minImageCount > caps.maxImageCount) sci.minImageCount = caps.maxImageCount;
  sci.imageFormat = vk.format;
  sci.imageColorSpace = space;
  sci.imageExtent = vk.extent;
  sci.imageArrayLayers = 1;
  sci.imageUsage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT;
  sci.preTransform = caps.currentTransform;
  sci.compositeAlpha = VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR;
  sci.presentMode = VK_PRESENT_MODE_FIFO_KHR;
  sci.clipped = VK_TRUE;
  if (vkCreateSwapchainKHR(vk.device, &sci, nullptr, &vk.swapchain) != VK_SUCCESS) return fail("swapchain");
  uint32_t n = 0;
  vkGetSwapchainImagesKHR(vk.device, vk.swapchain, &n, nullptr);
  vk.images.resize(n);
  vkGetSwapchainImagesKHR(vk.device, vk.swapchain, &n, vk.images.data());

  VkImageCreateInfo di{};
  di.sType = VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO;
  di.imageType = VK_IMAGE_TYPE_2D;
  di.format = VK_FORMAT_D32_SFLOAT;
  di.extent = {vk.extent.width, vk.extent.height, 1};
  di.mipLevels = 1;
  di.arrayLayers = 1;
  di.samples = VK_SAMPLE_COUNT_1_BIT;
  di.usage = VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT;
  if (vkCreateImage(vk.device, &di, nullptr, &vk.depth) != VK_SUCCESS) return fail("depth image");
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(vk.device, vk.depth, &req);
  VkPhysicalDeviceMemoryProperties props;
  vkGetPhysicalDeviceMemoryProperties(vk.physical, &props);
  VkMemoryAllocateInfo ai{};
  ai.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
  ai.allocationSize = req.size;
  ai.memoryTypeIndex = UINT32_MAX;
  for (uint32_t i = 0; i < props.memoryTypeCount && ai.memoryTypeIndex == UINT32_MAX; ++i)
    if (req.memoryTypeBits & (1u << i)) ai.memoryTypeIndex = i;
  if (vkAllocateMemory(vk.device, &ai, nullptr, &vk.depth_memory) != VK_SUCCESS) return fail("depth memory");
  vkBindImageMemory(vk.device, vk.depth, vk.depth_memory, 0);

  VkAttachmentDescription att[2]{};
  att[0].format = vk.format;
  att[0].samples = VK_SAMPLE_COUNT_1_BIT;
  att[0].loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
  att[0].storeOp = VK_ATTACHMENT_STORE_OP_STORE;
  att[0].stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
  att[0].stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  att[0].finalLayout = VK_IMAGE_LAYOUT_PRESENT_SRC_KHR;
  att[1] = att[0];
  att[1].format = VK_FORMAT_D32_SFLOAT;
  att[1].storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  att[1].finalLayout = VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
  VkAttachmentReference cref{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL}, dref{1, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL};
  VkSubpassDescription sub{};
  sub.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
  sub.colorAttachmentCount = 1;
  sub.pColorAttachments = &cref;
  sub.pDepthStencilAttachment = &dref;
  VkSubpassDependency dep{};
  dep.srcSubpass = VK_SUBPASS_EXTERNAL;
  dep.srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT |
                     VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT;
  dep.dstStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT |
                     VK_PIPELINE_STAGE_VERTEX_SHADER_BIT;
  dep.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  dep.dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT | VK_ACCESS_SHADER_READ_BIT;
  VkRenderPassCreateInfo rpi{};
  rpi.sType = VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO;
  rpi.attachmentCount = 2;
  rpi.pAttachments = att;
  rpi.subpassCount = 1;
  rpi.pSubpasses = &sub;
  rpi.dependencyCount = 1;
  rpi.pDependencies = &dep;
  if (vkCreateRenderPass(vk.device, &rpi, nullptr, &vk.pass) != VK_SUCCESS) return fail("render pass");

  auto view_of = [&](VkImage image, VkFormat format, VkImageAspectFlags aspect, VkImageView& out) {
    VkImageViewCreateInfo vi{};
    vi.sType = VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO;
    vi.image = image;
    vi.viewType = VK_IMAGE_VIEW_TYPE_2D;
    vi.format = format;
    vi.subresourceRange = {aspect, 0, 1, 0, 1};
    return vkCreateImageView(vk.device, &vi, nullptr, &out) == VK_SUCCESS;
  };
  if (!view_of(vk.depth, VK_FORMAT_D32_SFLOAT, VK_IMAGE_ASPECT_DEPTH_BIT, vk.depth_view)) return fail("depth view");
  vk.views.resize(n);
  vk.framebuffers.resize(n);
  for (uint32_t i = 0; i < n; ++i) {
    if (!view_of(vk.images[i], vk.format, VK_IMAGE_ASPECT_COLOR_BIT, vk.views[i])) return fail("image view");
    VkImageView both[2] = {vk.views[i], vk.depth_view};
    VkFramebufferCreateInfo fi{};
    fi.sType = VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO;
    fi.renderPass = vk.pass;
    fi.attachmentCount = 2;
    fi.pAttachments = both;
    fi.width = vk.extent.width;
    fi.height = vk.extent.height;
    fi.layers = 1;
    if (vkCreateFramebuffer(vk.device, &fi, nullptr, &vk.framebuffers[i]) != VK_SUCCESS) return fail("framebuffer");
  }
  VkCommandPoolCreateInfo pci{};
  pci.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
  pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pci.queueFamilyIndex = vk.family;
  if (vkCreateCommandPool(vk.device, &pci, nullptr, &vk.pool) != VK_SUCCESS) return fail("command pool");
  VkCommandBufferAllocateInfo cai{};
  cai.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
  cai.commandPool = vk.pool;
  cai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  cai.commandBufferCount = kFrames;
  if (vkAllocateCommandBuffers(vk.device, &cai, vk.cmd) != VK_SUCCESS) return fail("command buffers");
  for (uint32_t i = 0; i < kFrames; ++i) {
    VkFenceCreateInfo f{};
    f.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
    f.flags = VK_FENCE_CREATE_SIGNALED_BIT;
    VkSemaphoreCreateInfo s{};
    s.sType = VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO;
    if (vkCreateFence(vk.device, &f, nullptr, &vk.fence[i]) != VK_SUCCESS ||
        vkCreateSemaphore(vk.device, &s, nullptr, &vk.acquired[i]) != VK_SUCCESS ||
        vkCreateSemaphore(vk.device, &s, nullptr, &vk.rendered[i]) != VK_SUCCESS)
      return fail("sync objects");
  }
  return true;
}

void destroy(Vk& vk) {
  if (vk.device) {
    vkDeviceWaitIdle(vk.device);
    for (uint32_t i = 0; i < kFrames; ++i) {
      if (vk.fence[i]) vkDestroyFence(vk.device, vk.fence[i], nullptr);
      if (vk.acquired[i]) vkDestroySemaphore(vk.device, vk.acquired[i], nullptr);
      if (vk.rendered[i]) vkDestroySemaphore(vk.device, vk.rendered[i], nullptr);
    }
    if (vk.pool) vkDestroyCommandPool(vk.device, vk.pool, nullptr);
    for (VkFramebuffer f : vk.framebuffers) vkDestroyFramebuffer(vk.device, f, nullptr);
    for (VkImageView v : vk.views) vkDestroyImageView(vk.device, v, nullptr);
    if (vk.depth_view) vkDestroyImageView(vk.device, vk.depth_view, nullptr);
    if (vk.depth) vkDestroyImage(vk.device, vk.depth, nullptr);
    if (vk.depth_memory) vkFreeMemory(vk.device, vk.depth_memory, nullptr);
    if (vk.pass) vkDestroyRenderPass(vk.device, vk.pass, nullptr);
    if (vk.swapchain) vkDestroySwapchainKHR(vk.device, vk.swapchain, nullptr);
    vkDestroyDevice(vk.device, nullptr);
  }
  if (vk.surface) vkDestroySurfaceKHR(vk.instance, vk.surface, nullptr);
  if (vk.instance) vkDestroyInstance(vk.instance, nullptr);
}

// The centres of a stream's lattice cells inside its shown tiles (world space).
std::vector<float> streamed_centres(const TileStream& t, uint32_t tile_cells) {
  std::vector<float> out;
  const int32_t* cells = nullptr;
  size_t count = 0;
  if (!t.cells(cells, count) || tile_cells == 0) return out;
  const int32_t T = static_cast<int32_t>(tile_cells);
  auto tile = [T](int32_t c) { return c >= 0 ? c / T : -((-c + T - 1) / T); };
  for (size_t i = 0; i < count; ++i) {
    const int32_t* c = cells + 3 * i;
    if (!t.held().count({tile(c[0]), tile(c[1]), tile(c[2])})) continue;
    for (int a = 0; a < 3; ++a) out.push_back((static_cast<float>(c[a]) + 0.5f) * t.cell_metres());
  }
  return out;
}

// Small cubes at the conditioning cells, for the V key (a streamed volume's in its shown tiles).
std::vector<level::OpaqueVertex> voxel_cubes(Generator& g, const level::Level& lvl, const std::vector<LevelStream>& streams) {
  std::vector<level::OpaqueVertex> out;
  for (size_t vi = 0; vi < lvl.volumes.size(); ++vi) {
    const level::Volume& v = lvl.volumes[vi];
    float size = 0;
    std::vector<float> c;
    if (v.exemplar_scale) {
      for (const LevelStream& s : streams)
        if (s.volume == vi) c = streamed_centres(*s.stream, s.stream->tile_cells()), size = s.stream->cell_metres();
    } else {
      c = g.conditioning_centres(v, size);
    }
    const float h = 0.35f * size;
    static const int faces[6][4][3] = {{{-1, -1, 1}, {1, -1, 1}, {1, 1, 1}, {-1, 1, 1}},   {{-1, -1, -1}, {-1, 1, -1}, {1, 1, -1}, {1, -1, -1}},
                                       {{-1, 1, -1}, {-1, 1, 1}, {1, 1, 1}, {1, 1, -1}},   {{-1, -1, -1}, {1, -1, -1}, {1, -1, 1}, {-1, -1, 1}},
                                       {{1, -1, -1}, {1, 1, -1}, {1, 1, 1}, {1, -1, 1}},   {{-1, -1, -1}, {-1, -1, 1}, {-1, 1, 1}, {-1, 1, -1}}};
    static const float normals[6][3] = {{0, 0, 1}, {0, 0, -1}, {0, 1, 0}, {0, -1, 0}, {1, 0, 0}, {-1, 0, 0}};
    for (size_t i = 0; i + 2 < c.size(); i += 3)
      for (int f = 0; f < 6; ++f)
        for (int k : {0, 1, 2, 0, 2, 3}) {
          level::OpaqueVertex vx{};
          for (int a = 0; a < 3; ++a) {
            vx.position[a] = c[i + static_cast<size_t>(a)] + h * static_cast<float>(faces[f][k][a]);
            vx.normal[a] = normals[f][a];
          }
          vx.color[0] = 0.95f, vx.color[1] = 0.55f, vx.color[2] = 0.1f;
          out.push_back(vx);
        }
  }
  return out;
}

// One scripted input of EXG_HOST_INPUT.
struct ScriptedInput {
  uint32_t frame = 0;
  std::string action;  // tab, brush, voxels, save, left, right
  double x = 0, y = 0;
};

// "F:ACTION" tokens separated by spaces; false with the bad token.
bool parse_input_script(const char* text, std::vector<ScriptedInput>& out, std::string& bad) {
  std::istringstream in(text ? text : "");
  std::string token;
  while (in >> token) {
    ScriptedInput e;
    const size_t colon = token.find(':');
    char* end = nullptr;
    const unsigned long f = colon == std::string::npos ? 0 : std::strtoul(token.c_str(), &end, 10);
    if (colon == std::string::npos || end != token.c_str() + colon) return bad = token, false;
    e.frame = static_cast<uint32_t>(f);
    e.action = token.substr(colon + 1);
    const size_t at = e.action.find('@');
    if (at != std::string::npos) {
      if (std::sscanf(e.action.c_str() + at + 1, "%lf,%lf", &e.x, &e.y) != 2) return bad = token, false;
      e.action.resize(at);
    }
    if (e.action != "tab" && e.action != "brush" && e.action != "voxels" && e.action != "save" &&
        !((e.action == "left" || e.action == "right") && at != std::string::npos))
      return bad = token, false;
    out.push_back(e);
  }
  return true;
}

struct Input {
  bool dragging = false, fly = false, show_voxels = false;
  double x = 0, y = 0;
  float yaw = 35, pitch = 28, distance = 10;
  float eye[3] = {0, 0, 0}, look_yaw = 0, look_pitch = 0;
  int regenerate = -2;  // -2 none, -1 all, >= 0 one volume
  float wheel = 0;
  // The brush (B): strokes on the selected volume's coarse cells.
  bool brush = false, save = false, next_volume = false;
  float brush_radius = 1;
  double press_x = 0, press_y = 0;
  int stroke = -1;  // -1 none, else the mouse button that clicked (left adds, right removes)
  double stroke_x = 0, stroke_y = 0;
};

void key_callback(GLFWwindow* w, int key, int, int action, int mods) {
  if (action != GLFW_PRESS) return;
  Input& in = *static_cast<Input*>(glfwGetWindowUserPointer(w));
  if (key == GLFW_KEY_ESCAPE) glfwSetWindowShouldClose(w, 1);
  else if (key == GLFW_KEY_R) in.regenerate = -1;
  else if (key >= GLFW_KEY_1 && key <= GLFW_KEY_9) in.regenerate = key - GLFW_KEY_1;
  else if (key == GLFW_KEY_V) in.show_voxels = !in.show_voxels;
  else if (key == GLFW_KEY_F) in.fly = !in.fly;
  else if (key == GLFW_KEY_B) in.brush = !in.brush;
  else if (key == GLFW_KEY_TAB) in.next_volume = true;
  else if (key == GLFW_KEY_LEFT_BRACKET) in.brush_radius = std::fmax(0.0f, in.brush_radius - 0.5f);
  else if (key == GLFW_KEY_RIGHT_BRACKET) in.brush_radius = std::fmin(8.0f, in.brush_radius + 0.5f);
  else if (key == GLFW_KEY_S && (mods & GLFW_MOD_CONTROL)) in.save = true;
}

// A click (press and release within a few pixels) in brush mode is a stroke.
void button_callback(GLFWwindow* w, int button, int action, int) {
  Input& in = *static_cast<Input*>(glfwGetWindowUserPointer(w));
  double x, y;
  glfwGetCursorPos(w, &x, &y);
  if (action == GLFW_PRESS) in.press_x = x, in.press_y = y;
  else if (action == GLFW_RELEASE && in.brush && std::fabs(x - in.press_x) + std::fabs(y - in.press_y) < 4 &&
           (button == GLFW_MOUSE_BUTTON_LEFT || button == GLFW_MOUSE_BUTTON_RIGHT))
    in.stroke = button, in.stroke_x = x, in.stroke_y = y;
}

void scroll_callback(GLFWwindow* w, double, double dy) { static_cast<Input*>(glfwGetWindowUserPointer(w))->wheel += static_cast<float>(dy); }

}  // namespace

int run_window(exg_context* ctx, level::Level& lvl, const std::string& level_path, const std::string& save_path,
               Generator& generator, std::vector<VolumeResult>& results,
               GenerationOptions options, const float centre[3], const float camera[3], const Detail& detail,
               const StreamOptions& streaming) {
  if (!glfwInit()) return std::fprintf(stderr, "sample_host: no display (GLFW init failed); use --screenshot OUT.png\n"), 1;
  glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
  glfwWindowHint(GLFW_RESIZABLE, GLFW_FALSE);
  GLFWwindow* window = glfwCreateWindow(1280, 720, "excellgen sample host", nullptr, nullptr);
  if (!window) {
    glfwTerminate();
    return std::fprintf(stderr, "sample_host: cannot open a window; use --screenshot OUT.png\n"), 1;
  }
  Input in;
  in.yaw = camera[0], in.pitch = camera[1], in.distance = camera[2];
  glfwSetWindowUserPointer(window, &in);
  glfwSetKeyCallback(window, key_callback);
  glfwSetScrollCallback(window, scroll_callback);
  glfwSetMouseButtonCallback(window, button_callback);
  size_t selected = 0;  // the brush's volume
  std::string edit_message;
  Vk vk;
  int rc = 0;
  exg_renderer* renderer = nullptr;
  MeshPass meshes, voxels;
  std::string error;
  std::vector<uint32_t> sets(results.size(), 0);
  if (!create_device(window, vk) || !create_targets(window, vk)) rc = 1;
  if (rc == 0) {
    exg_vulkan_desc d;
    std::memset(&d, 0, sizeof d);
    d.struct_size = sizeof d;
    d.instance = vk.instance, d.physical_device = vk.physical, d.device = vk.device, d.queue_family = vk.family;
    d.get_instance_proc_addr = vkGetInstanceProcAddr;
    d.color_format = vk.format, d.depth_format = VK_FORMAT_D32_SFLOAT, d.render_pass = vk.pass;
    d.frames_in_flight = kFrames;
    if (exg_renderer_create(ctx, &d, &renderer) != EXG_OK) rc = 1;
  }
  if (rc == 0 && (!meshes.create(vk.physical, vk.device, vk.pass, lvl.opaque, error) ||
                  !voxels.create(vk.physical, vk.device, vk.pass, voxel_cubes(generator, lvl, {}), error))) {
    std::fprintf(stderr, "sample_host: %s\n", error.c_str());
    rc = 1;
  }
  auto upload = [&](size_t i) {
    if (sets[i]) exg_renderer_remove_set(renderer, sets[i]);
    sets[i] = 0;
    if (results[i].splats) exg_renderer_add_splats(renderer, results[i].splats, nullptr, &sets[i]);
  };
  for (size_t i = 0; rc == 0 && i < results.size(); ++i) upload(i);
  TileSink sink;
  sink.show = [&](const exg_splats* s) {
    uint32_t id = 0;
    return exg_renderer_add_splats(renderer, s, nullptr, &id) == EXG_OK ? id : 0u;
  };
  sink.hide = [&](uint32_t id) { exg_renderer_remove_set(renderer, id); };
  std::vector<LevelStream> streams;
  if (rc == 0) streams = open_streams(ctx, generator, lvl, streaming);
  std::optional<StreamWorker> worker;
  if (!streams.empty()) worker.emplace(streams);
  double last_tile_ms = 0;
  bool voxels_stale = !streams.empty();  // the voxel mesh lags the streamed tiles or an edit
  const char* frames_env = std::getenv("EXG_HOST_FRAMES");
  const long max_frames = frames_env ? std::strtol(frames_env, nullptr, 10) : -1;
  std::vector<ScriptedInput> script;
  std::string bad_input;
  if (!parse_input_script(std::getenv("EXG_HOST_INPUT"), script, bad_input)) {
    std::fprintf(stderr, "sample_host: EXG_HOST_INPUT: \"%s\" is not F:tab|brush|voxels|save|left@X,Y|right@X,Y\n", bad_input.c_str());
    rc = 1;
  }
  double last_generation_ms = 0, frame_ms = 0;
  uint64_t seed_round = 0;
  for (uint32_t frame = 0; rc == 0 && !glfwWindowShouldClose(window) && (max_frames < 0 || frame < max_frames); ++frame) {
    const auto t0 = std::chrono::steady_clock::now();
    glfwPollEvents();
    for (const ScriptedInput& e : script) {
      if (e.frame != frame) continue;
      if (e.action == "tab") in.next_volume = true;
      else if (e.action == "brush") in.brush = !in.brush;
      else if (e.action == "voxels") in.show_voxels = !in.show_voxels;
      else if (e.action == "save") in.save = true;
      else if (in.brush) in.stroke = e.action == "left" ? GLFW_MOUSE_BUTTON_LEFT : GLFW_MOUSE_BUTTON_RIGHT, in.stroke_x = e.x, in.stroke_y = e.y;
    }
    double x, y;
    glfwGetCursorPos(window, &x, &y);
    const bool down = glfwGetMouseButton(window, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
    if (down && in.dragging) {
      const float dx = static_cast<float>(x - in.x), dy = static_cast<float>(y - in.y);
      if (in.fly) in.look_yaw -= 0.3f * dx, in.look_pitch = std::fmax(-89.f, std::fmin(89.f, in.look_pitch - 0.3f * dy));
      else in.yaw -= 0.3f * dx, in.pitch = std::fmax(-5.f, std::fmin(89.f, in.pitch + 0.3f * dy));
    }
    in.dragging = down, in.x = x, in.y = y;
    in.distance *= std::pow(0.9f, in.wheel);
    in.wheel = 0;
    if (in.regenerate != -2) {
      GenerationOptions o = options;
      o.seed_offset = options.seed_offset + (++seed_round) * 1000;
      o.only = in.regenerate;
      if (in.regenerate < static_cast<int>(results.size())) {
        const auto g0 = std::chrono::steady_clock::now();
        vkDeviceWaitIdle(vk.device);
        generator.generate(lvl, o, results);
        for (size_t i = 0; i < results.size(); ++i)
          if (in.regenerate < 0 || static_cast<size_t>(in.regenerate) == i) upload(i);
        last_generation_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - g0).count();
      }
      in.regenerate = -2;
    }
    auto stream_of = [&](size_t volume) -> LevelStream* {
      for (LevelStream& st : streams)
        if (st.volume == volume) return &st;
      return nullptr;
    };
    if (in.next_volume) {
      in.next_volume = false;
      for (size_t k = 1; k <= lvl.volumes.size(); ++k) {
        const size_t i = (selected + k) % lvl.volumes.size();
        if (!lvl.volumes[i].exemplar_scale || stream_of(i)) {
          selected = i;
          break;
        }
      }
    }
    if (in.save) {
      in.save = false;
      std::map<int, std::vector<uint32_t>> edited;
      for (const level::Volume& v : lvl.volumes)
        if (v.has_cells) edited[v.node] = v.cells;
      std::map<int, LatticeEdits> lattice;
      for (const LevelStream& s : streams)
        if (!s.stream->cells_added().empty() || !s.stream->cells_removed().empty())
          lattice[lvl.volumes[s.volume].node] = {s.stream->cells_added(), s.stream->cells_removed()};
      edit_message =
          save_level_cells(level_path, save_path, edited, lattice, error) ? "saved " + save_path : "save failed: " + error;
      std::printf("%s\n", edit_message.c_str());
    }
    if (in.brush) in.show_voxels = true;
    CameraPose pose = orbit_pose(centre, in.yaw, in.pitch, in.distance);
    if (in.fly) {
      const float step = 0.01f * in.distance;
      const float ya = in.look_yaw * 3.14159265f / 180, pa = in.look_pitch * 3.14159265f / 180;
      const float f[3] = {std::cos(pa) * std::sin(ya), std::sin(pa), std::cos(pa) * std::cos(ya)};
      const float r[3] = {std::cos(ya), 0, -std::sin(ya)};
      if (frame == 0 || (in.eye[0] == 0 && in.eye[1] == 0 && in.eye[2] == 0)) std::memcpy(in.eye, pose.eye, sizeof in.eye);
      auto held = [&](int k) { return glfwGetKey(window, k) == GLFW_PRESS; };
      for (int a = 0; a < 3; ++a) {
        in.eye[a] += step * ((held(GLFW_KEY_W) - held(GLFW_KEY_S)) * f[a] + (held(GLFW_KEY_A) - held(GLFW_KEY_D)) * r[a]);
        if (a == 1) in.eye[a] += step * (held(GLFW_KEY_E) - held(GLFW_KEY_Q));
      }
      std::memcpy(pose.eye, in.eye, sizeof in.eye);
      for (int a = 0; a < 3; ++a) pose.target[a] = in.eye[a] + f[a];
    }
    // Streaming: show a finished tile, drop what fell out of the plan, ask for the next.
    if (worker) {
      size_t si = 0;
      TileKey key{};
      exg_splats* splats = nullptr;
      std::string tile_error;
      double ms = 0;
      std::vector<std::vector<TileKey>> plans(streams.size());
      for (size_t i = 0; i < streams.size(); ++i) plans[i] = streams[i].stream->plan(pose.target);
      if (worker->take(si, key, splats, tile_error, ms)) {
        if (splats) {
          streams[si].stream->commit(key, splats, ms, plans[si], sink), last_tile_ms = ms;
          voxels_stale = voxels_stale || streams[si].volume == selected;
          plans[si] = streams[si].stream->plan(pose.target);  // the held counts changed: so may the budget's cut
        } else {
          std::fprintf(stderr, "sample_host: volume %s: tile generation failed: %s\n", lvl.volumes[streams[si].volume].name.c_str(),
                       tile_error.c_str());
        }
      }
      bool asked = !worker->idle();
      for (size_t i = 0; i < streams.size(); ++i) {
        const std::vector<TileKey>& planned = plans[i];
        if (streams[i].stream->evict(planned, sink) && streams[i].volume == selected) voxels_stale = true;
        TileKey next{};
        if (!asked && streams[i].stream->next_missing(planned, nullptr, next)) {
          worker->post(i, next, streams[i].stream->keep(planned));
          asked = true;
        }
      }
    }
    const exg_view view = make_view(pose, vk.extent.width, vk.extent.height, detail);
    if (in.stroke >= 0 && selected < lvl.volumes.size()) {
      const BrushMode mode = in.stroke == GLFW_MOUSE_BUTTON_LEFT ? BrushMode::add : BrushMode::remove;
      // The ray under the cursor: the view's rows are right, down, forward.
      const float px = (static_cast<float>(in.stroke_x) - view.cx) / view.fx, py = (static_cast<float>(in.stroke_y) - view.cy) / view.fy;
      float dir[3];
      for (int a = 0; a < 3; ++a) dir[a] = view.rotation[a] * px + view.rotation[3 + a] * py + view.rotation[6 + a];
      bool changed = false;
      if (LevelStream* st = lvl.volumes[selected].exemplar_scale ? stream_of(selected) : nullptr) {
        // The streaming thread owns the tiled volume while it generates: the click waits for its tile.
        worker->wait_idle();
        size_t si = 0;
        TileKey key{};
        exg_splats* splats = nullptr;
        std::string tile_error;
        double ms = 0;
        if (worker->take(si, key, splats, tile_error, ms) && splats)
          streams[si].stream->commit(key, splats, ms, streams[si].stream->plan(pose.target), sink);
        edit_message = tile_brush_click(*st, lvl.volumes[selected], pose.eye, dir, mode, in.brush_radius, sink, changed);
        std::printf("brush: %s\n", edit_message.c_str());
        voxels_stale = voxels_stale || changed;
      } else {
        edit_message = brush_click(generator, lvl, selected, pose.eye, dir, mode, in.brush_radius, options, results, changed);
        std::printf("brush: %s\n", edit_message.c_str());
        if (changed) {
          upload(selected);
          last_generation_ms = results[selected].ms;
          voxels_stale = true;
        }
      }
    }
    in.stroke = -1;
    if (voxels_stale && in.show_voxels) {
      voxels_stale = false;
      vkDeviceWaitIdle(vk.device);  // the voxel mesh may be in flight
      voxels.destroy();
      if (!voxels.create(vk.physical, vk.device, vk.pass, voxel_cubes(generator, lvl, streams), error)) rc = 1;
    }
    float vp[16];
    view_projection(view, vp);

    const uint32_t slot = frame % kFrames;
    vkWaitForFences(vk.device, 1, &vk.fence[slot], VK_TRUE, UINT64_MAX);
    uint32_t image = 0;
    if (vkAcquireNextImageKHR(vk.device, vk.swapchain, UINT64_MAX, vk.acquired[slot], VK_NULL_HANDLE, &image) != VK_SUCCESS) break;
    vkResetFences(vk.device, 1, &vk.fence[slot]);
    VkCommandBuffer cmd = vk.cmd[slot];
    vkResetCommandBuffer(cmd, 0);
    VkCommandBufferBeginInfo bi{};
    bi.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    vkBeginCommandBuffer(cmd, &bi);
    exg_renderer_record_preprocess(renderer, cmd, &view);
    VkClearValue clear[2];
    clear[0].color = {{0.62f, 0.74f, 0.86f, 1.0f}};
    clear[1].depthStencil = {1.0f, 0};
    VkRenderPassBeginInfo rp{};
    rp.sType = VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO;
    rp.renderPass = vk.pass;
    rp.framebuffer = vk.framebuffers[image];
    rp.renderArea = {{0, 0}, vk.extent};
    rp.clearValueCount = 2;
    rp.pClearValues = clear;
    vkCmdBeginRenderPass(cmd, &rp, VK_SUBPASS_CONTENTS_INLINE);
    meshes.record(cmd, vp, vk.extent.width, vk.extent.height);
    if (in.show_voxels) voxels.record(cmd, vp, vk.extent.width, vk.extent.height);
    exg_renderer_record_draw(renderer, cmd);
    vkCmdEndRenderPass(cmd);
    vkEndCommandBuffer(cmd);
    const VkPipelineStageFlags wait = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
    VkSubmitInfo si{};
    si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
    si.waitSemaphoreCount = 1;
    si.pWaitSemaphores = &vk.acquired[slot];
    si.pWaitDstStageMask = &wait;
    si.commandBufferCount = 1;
    si.pCommandBuffers = &cmd;
    si.signalSemaphoreCount = 1;
    si.pSignalSemaphores = &vk.rendered[slot];
    vkQueueSubmit(vk.queue, 1, &si, vk.fence[slot]);
    VkPresentInfoKHR pi{};
    pi.sType = VK_STRUCTURE_TYPE_PRESENT_INFO_KHR;
    pi.waitSemaphoreCount = 1;
    pi.pWaitSemaphores = &vk.rendered[slot];
    pi.swapchainCount = 1;
    pi.pSwapchains = &vk.swapchain;
    pi.pImageIndices = &image;
    vkQueuePresentKHR(vk.queue, &pi);
    frame_ms = 0.9 * frame_ms + 0.1 * std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    size_t splats = 0, tiles = 0;
    for (const VolumeResult& r : results) splats += r.count;
    for (const LevelStream& st : streams) splats += st.stream->resident_splats(), tiles += st.stream->held().size();
    char title[320];
    std::snprintf(title, sizeof title, "excellgen sample host | %zu volumes, %zu splats, %zu tiles (last %.0f ms) | frame %.0f ms | last generation %.0f ms | %s | R/1-9 regenerate, V voxels, F fly",
                  results.size(), splats, tiles, last_tile_ms, frame_ms, last_generation_ms, in.fly ? "fly" : "orbit");
    if (in.brush && selected < lvl.volumes.size())
      std::snprintf(title, sizeof title, "excellgen | brush on %s, radius %.1f cells | %s | left adds, right removes, Tab next volume, [ ] radius, Ctrl+S saves, B ends | frame %.0f ms, last generation %.0f ms",
                    lvl.volumes[selected].name.c_str(), double(in.brush_radius), edit_message.c_str(), frame_ms, last_generation_ms);
    glfwSetWindowTitle(window, title);
    if (max_frames > 0 && frame + 1 == static_cast<uint32_t>(max_frames))
      std::printf("window: %u frames, frame_ms %.1f, streamed tiles %zu\n", frame + 1, frame_ms, tiles);
  }
  worker.reset();  // waits for the tile in flight
  if (vk.device) vkDeviceWaitIdle(vk.device);
  for (LevelStream& st : streams) st.stream->hide_all(sink);
  streams.clear();
  meshes.destroy();
  voxels.destroy();
  exg_renderer_destroy(renderer);
  destroy(vk);
  glfwDestroyWindow(window);
  glfwTerminate();
  return rc;
}

}  // namespace host
