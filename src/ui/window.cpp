#include "ui/window.h"

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_vulkan.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.h"

namespace relight::ui {

namespace {

std::string& glfw_error() {
  static std::string last;
  return last;
}

void on_glfw_error(int, const char* text) { glfw_error() = text ? text : "unknown GLFW error"; }

// GLFW is initialised once per process (the window and available() share it).
bool init_glfw(std::string* why) {
  static bool done = false, ok = false;
  if (!done) {
    done = true;
    glfwSetErrorCallback(on_glfw_error);
    ok = glfwInit() == GLFW_TRUE;
    if (ok && !glfwVulkanSupported()) {
      glfw_error() = "GLFW finds no Vulkan loader that can present";
      ok = false;
    }
  }
  if (!ok && why) *why = glfw_error();
  return ok;
}

void check_imgui(VkResult r) {
  if (r != VK_SUCCESS) throw Error("Vulkan: ImGui backend: VkResult " + std::to_string(static_cast<int>(r)));
}

void barrier(VkCommandBuffer cmd, VkImage image, VkImageLayout from, VkImageLayout to, VkAccessFlags src,
             VkAccessFlags dst, VkPipelineStageFlags src_stage, VkPipelineStageFlags dst_stage) {
  gpu::image_barrier(cmd, image, {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1}, from, to, src, dst, src_stage, dst_stage);
}

}  // namespace

bool Window::available(std::string* why) { return init_glfw(why); }

namespace {
std::string key_name(int key) {
  if (key >= GLFW_KEY_A && key <= GLFW_KEY_Z) return std::string(1, char('a' + (key - GLFW_KEY_A)));
  if (key >= GLFW_KEY_0 && key <= GLFW_KEY_9) return std::string(1, char('0' + (key - GLFW_KEY_0)));
  if (key >= GLFW_KEY_F1 && key <= GLFW_KEY_F12) return "f" + std::to_string(1 + key - GLFW_KEY_F1);
  switch (key) {
    case GLFW_KEY_ESCAPE: return "escape";
    case GLFW_KEY_DELETE: return "delete";
    case GLFW_KEY_BACKSPACE: return "backspace";
    case GLFW_KEY_ENTER: return "enter";
    case GLFW_KEY_TAB: return "tab";
    case GLFW_KEY_SPACE: return "space";
    case GLFW_KEY_LEFT: return "left";
    case GLFW_KEY_RIGHT: return "right";
    case GLFW_KEY_UP: return "up";
    case GLFW_KEY_DOWN: return "down";
    case GLFW_KEY_EQUAL:
    case GLFW_KEY_KP_ADD: return "plus";
    case GLFW_KEY_MINUS:
    case GLFW_KEY_KP_SUBTRACT: return "minus";
    default: return "";
  }
}
Window* g_window = nullptr;  // the process's one window (GLFW callbacks carry no context of ours)
}  // namespace

void Window::on_key(GLFWwindow*, int key, int, int action, int mods) {
  if (action != GLFW_PRESS || !g_window) return;
  const std::string name = key_name(key);
  if (name.empty()) return;
  g_window->keys_.push_back(std::string(mods & GLFW_MOD_CONTROL ? "ctrl+" : "") + (mods & GLFW_MOD_SHIFT ? "shift+" : "") +
                            (mods & GLFW_MOD_ALT ? "alt+" : "") + name);
}

void Window::on_button(GLFWwindow* w, int button, int action, int mods) {
  if (button != GLFW_MOUSE_BUTTON_LEFT || !g_window || (action != GLFW_PRESS && action != GLFW_RELEASE)) return;
  double x = 0, y = 0;
  glfwGetCursorPos(w, &x, &y);
  g_window->buttons_.push_back({action == GLFW_PRESS, float(x), float(y), (mods & GLFW_MOD_ALT) != 0,
                                (mods & (GLFW_MOD_CONTROL | GLFW_MOD_SHIFT)) != 0});
}

std::vector<Window::Button> Window::take_buttons() {
  std::vector<Button> out;
  out.swap(buttons_);
  return out;
}

std::vector<std::string> Window::take_keys() {
  std::vector<std::string> out;
  out.swap(keys_);
  return out;
}

Window::Window(int width, int height, const std::string& title, bool validation) {
  std::string why;
  if (!init_glfw(&why)) throw Error("no display for a window (" + why + "): use `relight render` instead");
  glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
  glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
  window_ = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
  if (!window_) throw Error("cannot open a window (" + glfw_error() + "): use `relight render` instead");

  gpu::ContextOptions co;
  co.validation = validation;
  uint32_t n = 0;
  const char** names = glfwGetRequiredInstanceExtensions(&n);
  for (uint32_t i = 0; i < n; ++i) co.instance_extensions.push_back(names[i]);
  co.make_surface = [this](VkInstance instance) {
    VkSurfaceKHR s = VK_NULL_HANDLE;
    if (glfwCreateWindowSurface(instance, window_, nullptr, &s) != VK_SUCCESS)
      throw Error("Vulkan: cannot make a surface for the window (" + glfw_error() + ")");
    return s;
  };
  ctx_ = std::make_unique<gpu::Context>(co);
  VkDevice d = ctx_->device();

  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = ctx_->pool();
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  RELIGHT_VK(vkAllocateCommandBuffers(d, &ai, &cmd_));
  VkFenceCreateInfo fi{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  RELIGHT_VK(vkCreateFence(d, &fi, nullptr, &fence_));
  VkSemaphoreCreateInfo si{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
  RELIGHT_VK(vkCreateSemaphore(d, &si, nullptr, &acquired_));
  RELIGHT_VK(vkCreateSemaphore(d, &si, nullptr, &rendered_));

  glfwGetFramebufferSize(window_, &width_, &height_);
  create_swapchain();

  // Dear ImGui over the swapchain's render pass; no imgui.ini (a session's layout is its own).
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;
  ImGui::StyleColorsDark();
  // Ours first: ImGui's backend calls the callback it finds installed after its own.
  g_window = this;
  glfwSetKeyCallback(window_, &Window::on_key);
  glfwSetMouseButtonCallback(window_, &Window::on_button);
  ImGui_ImplGlfw_InitForVulkan(window_, true);
  VkDescriptorPoolSize ps{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 16};
  VkDescriptorPoolCreateInfo dpi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  dpi.flags = VK_DESCRIPTOR_POOL_CREATE_FREE_DESCRIPTOR_SET_BIT;
  dpi.maxSets = 16;
  dpi.poolSizeCount = 1;
  dpi.pPoolSizes = &ps;
  RELIGHT_VK(vkCreateDescriptorPool(d, &dpi, nullptr, &imgui_pool_));
  ImGui_ImplVulkan_InitInfo ii{};
  ii.Instance = ctx_->instance();
  ii.PhysicalDevice = ctx_->physical();
  ii.Device = d;
  ii.QueueFamily = ctx_->queue_family();
  ii.Queue = ctx_->queue();
  ii.DescriptorPool = imgui_pool_;
  ii.MinImageCount = 2;
  ii.ImageCount = static_cast<uint32_t>(std::max<size_t>(images_.size(), 2));
  ii.MSAASamples = VK_SAMPLE_COUNT_1_BIT;
  ii.CheckVkResultFn = check_imgui;
  ImGui_ImplVulkan_Init(&ii, render_pass_);
  imgui_ = true;
  gpu::Commands fonts(*ctx_, 0);
  ImGui_ImplVulkan_CreateFontsTexture(fonts.begin());
  fonts.submit_and_wait();
  ImGui_ImplVulkan_DestroyFontUploadObjects();
}

Window::~Window() {
  if (ctx_) {
    VkDevice d = ctx_->device();
    vkDeviceWaitIdle(d);
    if (imgui_) {
      ImGui_ImplVulkan_Shutdown();
      ImGui_ImplGlfw_Shutdown();
      ImGui::DestroyContext();
    }
    staging_.reset();
    readback_.reset();
    if (frame_image_) vkDestroyImage(d, frame_image_, nullptr);
    if (frame_memory_) vkFreeMemory(d, frame_memory_, nullptr);
    destroy_swapchain();
    if (render_pass_) vkDestroyRenderPass(d, render_pass_, nullptr);
    if (imgui_pool_) vkDestroyDescriptorPool(d, imgui_pool_, nullptr);
    if (acquired_) vkDestroySemaphore(d, acquired_, nullptr);
    if (rendered_) vkDestroySemaphore(d, rendered_, nullptr);
    if (fence_) vkDestroyFence(d, fence_, nullptr);
    if (cmd_) vkFreeCommandBuffers(d, ctx_->pool(), 1, &cmd_);
    ctx_.reset();
  }
  if (window_) glfwDestroyWindow(window_);
  if (g_window == this) g_window = nullptr;
}

bool Window::should_close() const { return glfwWindowShouldClose(window_); }
void Window::set_should_close(bool close) { glfwSetWindowShouldClose(window_, close ? GLFW_TRUE : GLFW_FALSE); }
void Window::set_title(const std::string& title) { glfwSetWindowTitle(window_, title.c_str()); }

void Window::poll() {
  glfwPollEvents();
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  // Minimised: nothing to draw; wait for the window to come back (or to be closed).
  while ((w == 0 || h == 0) && !glfwWindowShouldClose(window_)) {
    glfwWaitEvents();
    glfwGetFramebufferSize(window_, &w, &h);
  }
  if (w != width_ || h != height_) need_resize_ = true;
  width_ = w, height_ = h;
}

void Window::create_swapchain() {
  VkPhysicalDevice pd = ctx_->physical();
  VkDevice d = ctx_->device();
  VkSurfaceKHR surface = ctx_->surface();
  VkSurfaceCapabilitiesKHR caps;
  RELIGHT_VK(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(pd, surface, &caps));
  uint32_t nf = 0;
  RELIGHT_VK(vkGetPhysicalDeviceSurfaceFormatsKHR(pd, surface, &nf, nullptr));
  std::vector<VkSurfaceFormatKHR> formats(nf);
  RELIGHT_VK(vkGetPhysicalDeviceSurfaceFormatsKHR(pd, surface, &nf, formats.data()));
  // The frame arrives display-referred (OCIO's output): a UNORM format shows it as it is.
  VkSurfaceFormatKHR chosen = formats.empty() ? VkSurfaceFormatKHR{VK_FORMAT_B8G8R8A8_UNORM, VK_COLOR_SPACE_SRGB_NONLINEAR_KHR} : formats[0];
  for (const auto& f : formats)
    if (f.format == VK_FORMAT_B8G8R8A8_UNORM || f.format == VK_FORMAT_R8G8B8A8_UNORM) {
      chosen = f;
      break;
    }
  if (chosen.format != VK_FORMAT_B8G8R8A8_UNORM && chosen.format != VK_FORMAT_R8G8B8A8_UNORM)
    throw Error("Vulkan: the window offers no 8-bit UNORM swapchain format");
  format_ = chosen.format;
  uint32_t nm = 0;
  RELIGHT_VK(vkGetPhysicalDeviceSurfacePresentModesKHR(pd, surface, &nm, nullptr));
  std::vector<VkPresentModeKHR> modes(nm);
  RELIGHT_VK(vkGetPhysicalDeviceSurfacePresentModesKHR(pd, surface, &nm, modes.data()));
  // Frames as soon as they are made (the frame rate is the relighter's, not the display's).
  VkPresentModeKHR mode = VK_PRESENT_MODE_FIFO_KHR;
  for (VkPresentModeKHR m : {VK_PRESENT_MODE_MAILBOX_KHR, VK_PRESENT_MODE_IMMEDIATE_KHR})
    if (mode == VK_PRESENT_MODE_FIFO_KHR && std::find(modes.begin(), modes.end(), m) != modes.end()) mode = m;
  extent_ = caps.currentExtent;
  if (extent_.width == UINT32_MAX) {
    extent_.width = std::clamp<uint32_t>(uint32_t(width_), caps.minImageExtent.width, caps.maxImageExtent.width);
    extent_.height = std::clamp<uint32_t>(uint32_t(height_), caps.minImageExtent.height, caps.maxImageExtent.height);
  }
  if (!(caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_DST_BIT))
    throw Error("Vulkan: the window's images cannot be copied into (no TRANSFER_DST usage)");
  VkSwapchainCreateInfoKHR sci{VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR};
  sci.surface = surface;
  sci.minImageCount = std::max(caps.minImageCount, 2u);
  if (caps.maxImageCount) sci.minImageCount = std::min(sci.minImageCount + 1, caps.maxImageCount);
  sci.imageFormat = format_;
  sci.imageColorSpace = chosen.colorSpace;
  sci.imageExtent = extent_;
  sci.imageArrayLayers = 1;
  sci.imageUsage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT |
                   (caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_SRC_BIT);
  sci.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
  sci.preTransform = caps.currentTransform;
  sci.compositeAlpha = (caps.supportedCompositeAlpha & VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR)
                           ? VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR
                           : static_cast<VkCompositeAlphaFlagBitsKHR>(caps.supportedCompositeAlpha & -caps.supportedCompositeAlpha);
  sci.presentMode = mode;
  sci.clipped = VK_TRUE;
  RELIGHT_VK(vkCreateSwapchainKHR(d, &sci, nullptr, &swapchain_));
  uint32_t ni = 0;
  RELIGHT_VK(vkGetSwapchainImagesKHR(d, swapchain_, &ni, nullptr));
  images_.resize(ni);
  RELIGHT_VK(vkGetSwapchainImagesKHR(d, swapchain_, &ni, images_.data()));

  if (!render_pass_) {
    // The frame and background are copied in first: the pass loads them and ImGui draws over.
    VkAttachmentDescription a{};
    a.format = format_;
    a.samples = VK_SAMPLE_COUNT_1_BIT;
    a.loadOp = VK_ATTACHMENT_LOAD_OP_LOAD;
    a.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
    a.stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
    a.stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
    a.initialLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
    a.finalLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
    VkAttachmentReference ref{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
    VkSubpassDescription sub{};
    sub.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
    sub.colorAttachmentCount = 1;
    sub.pColorAttachments = &ref;
    VkSubpassDependency dep{};
    dep.srcSubpass = VK_SUBPASS_EXTERNAL;
    dep.dstSubpass = 0;
    dep.srcStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
    dep.dstStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
    dep.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    dep.dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
    VkRenderPassCreateInfo rpi{VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO};
    rpi.attachmentCount = 1;
    rpi.pAttachments = &a;
    rpi.subpassCount = 1;
    rpi.pSubpasses = &sub;
    rpi.dependencyCount = 1;
    rpi.pDependencies = &dep;
    RELIGHT_VK(vkCreateRenderPass(d, &rpi, nullptr, &render_pass_));
  }
  for (VkImage image : images_) {
    VkImageViewCreateInfo vci{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    vci.image = image;
    vci.viewType = VK_IMAGE_VIEW_TYPE_2D;
    vci.format = format_;
    vci.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    VkImageView view;
    RELIGHT_VK(vkCreateImageView(d, &vci, nullptr, &view));
    views_.push_back(view);
    VkFramebufferCreateInfo fbi{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
    fbi.renderPass = render_pass_;
    fbi.attachmentCount = 1;
    fbi.pAttachments = &view;
    fbi.width = extent_.width;
    fbi.height = extent_.height;
    fbi.layers = 1;
    VkFramebuffer fb;
    RELIGHT_VK(vkCreateFramebuffer(d, &fbi, nullptr, &fb));
    framebuffers_.push_back(fb);
  }
  readback_.reset();
  need_resize_ = false;
}

void Window::destroy_swapchain() {
  VkDevice d = ctx_->device();
  for (VkFramebuffer fb : framebuffers_) vkDestroyFramebuffer(d, fb, nullptr);
  for (VkImageView v : views_) vkDestroyImageView(d, v, nullptr);
  framebuffers_.clear();
  views_.clear();
  images_.clear();
  if (swapchain_) vkDestroySwapchainKHR(d, swapchain_, nullptr);
  swapchain_ = VK_NULL_HANDLE;
}

void Window::ensure_frame_image(int w, int h) {
  if (frame_image_ && w == frame_w_ && h == frame_h_) return;
  VkDevice d = ctx_->device();
  vkDeviceWaitIdle(d);
  if (frame_image_) vkDestroyImage(d, frame_image_, nullptr);
  if (frame_memory_) vkFreeMemory(d, frame_memory_, nullptr);
  VkImageCreateInfo ici{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  ici.imageType = VK_IMAGE_TYPE_2D;
  ici.format = VK_FORMAT_B8G8R8A8_UNORM;
  ici.extent = {uint32_t(w), uint32_t(h), 1};
  ici.mipLevels = 1;
  ici.arrayLayers = 1;
  ici.samples = VK_SAMPLE_COUNT_1_BIT;
  ici.tiling = VK_IMAGE_TILING_OPTIMAL;
  ici.usage = VK_IMAGE_USAGE_TRANSFER_DST_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
  ici.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  RELIGHT_VK(vkCreateImage(d, &ici, nullptr, &frame_image_));
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(d, frame_image_, &req);
  VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  mai.allocationSize = req.size;
  mai.memoryTypeIndex = ctx_->memory_type(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  RELIGHT_VK(vkAllocateMemory(d, &mai, nullptr, &frame_memory_));
  RELIGHT_VK(vkBindImageMemory(d, frame_image_, frame_memory_, 0));
  staging_ = std::make_unique<gpu::Buffer>(*ctx_, size_t(w) * h * 4, true);
  frame_w_ = w, frame_h_ = h;
}

void Window::begin_frame() {
  ImGui_ImplVulkan_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
}

void Window::present(const FramePixels& frame, bool changed, const Placement& at, Screenshot* screenshot) {
  const int fw = frame.width, fh = frame.height;
  ImGui::Render();
  if (minimized()) return;
  VkDevice d = ctx_->device();
  if (need_resize_) {
    vkDeviceWaitIdle(d);
    destroy_swapchain();
    create_swapchain();
  }
  uint32_t index = 0;
  VkResult r = vkAcquireNextImageKHR(d, swapchain_, UINT64_MAX, acquired_, VK_NULL_HANDLE, &index);
  if (r == VK_ERROR_OUT_OF_DATE_KHR) {
    need_resize_ = true;
    return;
  }
  if (r != VK_SUBOPTIMAL_KHR) RELIGHT_VK(r);
  const size_t bytes = size_t(std::max(fw, 0)) * std::max(fh, 0) * 4;
  const bool have_frame = fw > 0 && fh > 0 &&
                          (frame.device ? frame.device->size() >= bytes : frame.host && frame.host->size() == bytes);
  const bool fresh_image = have_frame && (!frame_image_ || fw != frame_w_ || fh != frame_h_);
  if (have_frame) ensure_frame_image(fw, fh);
  if (have_frame && (changed || fresh_image) && !frame.device) staging_->upload(frame.host->data(), bytes);

  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  RELIGHT_VK(vkResetCommandBuffer(cmd_, 0));
  RELIGHT_VK(vkBeginCommandBuffer(cmd_, &bi));
  VkImage target = images_[index];
  if (have_frame && (changed || fresh_image)) {
    barrier(cmd_, frame_image_, fresh_image ? VK_IMAGE_LAYOUT_UNDEFINED : VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
            VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_ACCESS_TRANSFER_READ_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
            VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT);
    VkBufferImageCopy copy{};
    copy.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    copy.imageExtent = {uint32_t(fw), uint32_t(fh), 1};
    vkCmdCopyBufferToImage(cmd_, frame.device ? frame.device->handle() : staging_->handle(), frame_image_,
                           VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &copy);
    barrier(cmd_, frame_image_, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
            VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_TRANSFER_READ_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
            VK_PIPELINE_STAGE_TRANSFER_BIT);
  }
  barrier(cmd_, target, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 0, VK_ACCESS_TRANSFER_WRITE_BIT,
          VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT);
  VkClearColorValue background{};
  background.float32[0] = background.float32[1] = background.float32[2] = 0.09f;
  background.float32[3] = 1;
  VkImageSubresourceRange whole{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  vkCmdClearColorImage(cmd_, target, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, &background, 1, &whole);
  barrier(cmd_, target, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
          VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
          VK_PIPELINE_STAGE_TRANSFER_BIT);  // (the blit writes over the cleared texels)
  if (have_frame && frame_image_) {
    // The frame's part inside the window, window pixels [x0, x1) from frame pixels (x - at.x) / zoom.
    const float z = std::max(at.zoom, 1e-3f);
    const float x0 = std::max(0.0f, float(at.x)), y0 = std::max(0.0f, float(at.y));
    const float x1 = std::min(float(extent_.width), at.x + fw * z), y1 = std::min(float(extent_.height), at.y + fh * z);
    if (x1 > x0 + 0.5f && y1 > y0 + 0.5f) {
      VkImageBlit blit{};
      blit.srcSubresource = blit.dstSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
      auto src = [&](float w, float origin, int size) {
        return std::clamp(int(std::lround((w - origin) / z)), 0, size);
      };
      blit.srcOffsets[0] = {src(x0, float(at.x), fw), src(y0, float(at.y), fh), 0};
      blit.srcOffsets[1] = {src(x1, float(at.x), fw), src(y1, float(at.y), fh), 1};
      blit.dstOffsets[0] = {int(std::lround(x0)), int(std::lround(y0)), 0};
      blit.dstOffsets[1] = {int(std::lround(x1)), int(std::lround(y1)), 1};
      if (blit.srcOffsets[1].x > blit.srcOffsets[0].x && blit.srcOffsets[1].y > blit.srcOffsets[0].y)
        vkCmdBlitImage(cmd_, frame_image_, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, target,
                       VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &blit, VK_FILTER_NEAREST);
    }
  }
  barrier(cmd_, target, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
          VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT,
          VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT);
  VkRenderPassBeginInfo rbi{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
  rbi.renderPass = render_pass_;
  rbi.framebuffer = framebuffers_[index];
  rbi.renderArea = {{0, 0}, extent_};
  vkCmdBeginRenderPass(cmd_, &rbi, VK_SUBPASS_CONTENTS_INLINE);
  ImGui_ImplVulkan_RenderDrawData(ImGui::GetDrawData(), cmd_);
  vkCmdEndRenderPass(cmd_);
  const size_t shot_bytes = size_t(extent_.width) * extent_.height * 4;
  if (screenshot) {
    if (!readback_ || readback_->size() < shot_bytes) readback_ = std::make_unique<gpu::Buffer>(*ctx_, shot_bytes, true);
    barrier(cmd_, target, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
            VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT, VK_ACCESS_TRANSFER_READ_BIT,
            VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT);
    VkBufferImageCopy copy{};
    copy.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    copy.imageExtent = {extent_.width, extent_.height, 1};
    vkCmdCopyImageToBuffer(cmd_, target, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback_->handle(), 1, &copy);
    barrier(cmd_, target, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR,
            VK_ACCESS_TRANSFER_READ_BIT, 0, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT);
  } else {
    barrier(cmd_, target, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR,
            VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT, 0, VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT,
            VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT);
  }
  RELIGHT_VK(vkEndCommandBuffer(cmd_));
  VkPipelineStageFlags wait = VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.waitSemaphoreCount = 1;
  si.pWaitSemaphores = &acquired_;
  si.pWaitDstStageMask = &wait;
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd_;
  si.signalSemaphoreCount = 1;
  si.pSignalSemaphores = &rendered_;
  RELIGHT_VK(vkResetFences(d, 1, &fence_));
  RELIGHT_VK(vkQueueSubmit(ctx_->queue(), 1, &si, fence_));
  VkPresentInfoKHR pi{VK_STRUCTURE_TYPE_PRESENT_INFO_KHR};
  pi.waitSemaphoreCount = 1;
  pi.pWaitSemaphores = &rendered_;
  pi.swapchainCount = 1;
  pi.pSwapchains = &swapchain_;
  pi.pImageIndices = &index;
  r = vkQueuePresentKHR(ctx_->queue(), &pi);
  if (r == VK_ERROR_OUT_OF_DATE_KHR || r == VK_SUBOPTIMAL_KHR)
    need_resize_ = true;
  else
    RELIGHT_VK(r);
  // One frame in flight: the relighter's next frame uses the same queue anyway.
  RELIGHT_VK(vkWaitForFences(d, 1, &fence_, VK_TRUE, UINT64_MAX));
  if (screenshot) {
    screenshot->width = int(extent_.width);
    screenshot->height = int(extent_.height);
    screenshot->rgb.resize(size_t(extent_.width) * extent_.height * 3);
    const bool bgr = format_ == VK_FORMAT_B8G8R8A8_UNORM;
    readback_->read(shot_bytes, [&](const void* p) {
      const uint8_t* px = static_cast<const uint8_t*>(p);
      for (size_t i = 0; i < size_t(extent_.width) * extent_.height; ++i) {
        screenshot->rgb[3 * i + 0] = px[4 * i + (bgr ? 2 : 0)];
        screenshot->rgb[3 * i + 1] = px[4 * i + 1];
        screenshot->rgb[3 * i + 2] = px[4 * i + (bgr ? 0 : 2)];
      }
    });
  }
}

}  // namespace relight::ui
