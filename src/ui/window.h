#pragma once
// The interactive session's window: GLFW, a Vulkan swapchain on the same device the GPU path
// relights on, and Dear ImGui (1.86, its GLFW and Vulkan backends). Each frame the relit image
// (display-referred, 8 bits) is copied into the swapchain image at its place in the viewport,
// ImGui's panels are drawn over it and the image is presented; a screenshot reads the
// presented pixels back.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "gpu/vulkan.h"

struct GLFWwindow;

namespace relight::ui {

// Where the frame goes in the window: its top-left pixel and the zoom (window pixels per frame
// pixel; 1 = 1:1). Parts outside the window are clipped.
struct Placement {
  int x = 0, y = 0;
  float zoom = 1;
};

class Window {
 public:
  // Whether a window can be opened (GLFW initialises: an X11 or Wayland display is reachable
  // and Vulkan can present). `why` says what is missing.
  static bool available(std::string* why);
  // `validation`: Vulkan validation layers on (their messages: context().validation_messages()).
  Window(int width, int height, const std::string& title, bool validation);
  ~Window();
  Window(const Window&) = delete;
  Window& operator=(const Window&) = delete;

  gpu::Context& context() { return *ctx_; }
  GLFWwindow* handle() const { return window_; }
  bool should_close() const;
  void set_should_close(bool close);
  void set_title(const std::string& title);
  // Window size in pixels (the framebuffer: 0 x 0 while minimised).
  int width() const { return width_; }
  int height() const { return height_; }
  bool minimized() const { return width_ == 0 || height_ == 0; }
  // Processes window events (blocking while minimised, until restored or closed).
  void poll();
  // The key presses since the last call, in order, as "ctrl+shift+alt+KEY" names (KEY: a-z,
  // 0-9, escape, delete, backspace, enter, tab, space, left, right, up, down, f1-f12, plus,
  // minus; as ui/replay.h names them). Queued by a GLFW callback: a press and release that
  // both fall between two frames still count (ImGui 1.86 only sees key states).
  std::vector<std::string> take_keys();
  // Left-button presses and releases since the last call, in order, where they happened
  // (window pixels), for the same reason.
  struct Button {
    bool down = false;
    float x = 0, y = 0;
    bool alt = false, extend = false;  // alt held; ctrl or shift held
  };
  std::vector<Button> take_buttons();

  // ImGui frame: begin, then the caller builds its panels, then present().
  void begin_frame();
  // The frame's pixels (width x height, 8-bit B, G, R, A; row 0 at the top), copied into the
  // window's image when `changed`; drawn at `placement` over the background, the panels over it. With
  // `screenshot`, the presented pixels are read back into it (RGB, 8 bits, window size).
  struct Screenshot {
    int width = 0, height = 0;
    std::vector<uint8_t> rgb;
  };
  // The frame's pixels: on the host, or in a device buffer of this window's context (written
  // by earlier submissions on its queue; no host round trip: gpu::GpuViewportDisplay).
  struct FramePixels {
    const std::vector<uint8_t>* host = nullptr;
    const gpu::Buffer* device = nullptr;
    int width = 0, height = 0;
  };
  void present(const FramePixels& frame, bool changed, const Placement& placement, Screenshot* screenshot = nullptr);

 private:
  void create_swapchain();
  void destroy_swapchain();
  void ensure_frame_image(int w, int h);

  GLFWwindow* window_ = nullptr;
  std::unique_ptr<gpu::Context> ctx_;
  int width_ = 0, height_ = 0;
  VkSwapchainKHR swapchain_ = VK_NULL_HANDLE;
  VkFormat format_ = VK_FORMAT_UNDEFINED;
  VkExtent2D extent_{};
  std::vector<VkImage> images_;
  std::vector<VkImageView> views_;
  std::vector<VkFramebuffer> framebuffers_;
  VkRenderPass render_pass_ = VK_NULL_HANDLE;
  VkDescriptorPool imgui_pool_ = VK_NULL_HANDLE;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  VkSemaphore acquired_ = VK_NULL_HANDLE, rendered_ = VK_NULL_HANDLE;
  bool imgui_ = false, need_resize_ = false;
  std::vector<std::string> keys_;
  std::vector<Button> buttons_;
  static void on_button(GLFWwindow* w, int button, int action, int mods);
  static void on_key(GLFWwindow* w, int key, int scancode, int action, int mods);
  // The frame's 8-bit copy on the device (image + its host-visible staging buffer).
  VkImage frame_image_ = VK_NULL_HANDLE;
  VkDeviceMemory frame_memory_ = VK_NULL_HANDLE;
  int frame_w_ = 0, frame_h_ = 0;
  std::unique_ptr<gpu::Buffer> staging_;
  std::unique_ptr<gpu::Buffer> readback_;
};

}  // namespace relight::ui
