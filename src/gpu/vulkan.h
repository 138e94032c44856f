#pragma once
// Vulkan, wrapped once: headless compute context, buffers, compute pipelines, one-shot
// command submission and timestamps. Every VkResult goes through check(), which names the
// call. Device selection records why each device was rejected. src/gpu never sees Embree.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <functional>
#include <initializer_list>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_set>
#include <vector>

#include "core/error.h"

namespace relight::gpu {

void check(VkResult result, const char* call);
#define RELIGHT_VK(call) ::relight::gpu::check((call), #call)

struct DeviceReport {
  std::string name;
  bool chosen = false;
  std::string reason;  // why it was rejected, or why it was chosen
};

// How shaders read their large read-only arrays: storage buffers, or uniform texel buffers.
// CPU implementations (lavapipe) gather texel-buffer reads across the SIMD lanes but load
// storage buffers one lane at a time, with a branch per lane and component; GPUs do both well
// and have larger storage-buffer limits. Auto: texels on CPU devices, storage on GPUs.
enum class Loads { Auto, Storage, Texels };

struct ContextOptions {
  bool validation = false;  // enable VK_LAYER_KHRONOS_validation and capture its messages
  std::string device;       // substring of the device name to prefer; empty: best available
  Loads loads = Loads::Auto;
  // Presentation (the interactive window): the instance extensions its surface needs
  // (glfwGetRequiredInstanceExtensions) and a function that makes the surface once the instance
  // exists. The chosen device must then have a graphics and compute queue that presents to it
  // (others are rejected, saying so); VK_KHR_swapchain is enabled on it.
  std::vector<std::string> instance_extensions;
  std::function<VkSurfaceKHR(VkInstance)> make_surface;
};

class Context {
 public:
  explicit Context(const ContextOptions& options = {});
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  VkInstance instance() const { return instance_; }
  VkSurfaceKHR surface() const { return surface_; }  // ContextOptions::make_surface's, owned here
  VkDevice device() const { return device_; }
  VkPhysicalDevice physical() const { return physical_; }
  VkQueue queue() const { return queue_; }
  uint32_t queue_family() const { return family_; }
  VkCommandPool pool() const { return pool_; }
  const std::string& name() const { return name_; }
  float timestamp_period_ns() const { return timestamp_period_; }
  uint32_t subgroup_size() const { return subgroup_size_; }
  uint32_t max_texel_elements() const { return max_texels_; }
  // Whether pipelines should read through texel buffers (ContextOptions::loads resolved);
  // a pipeline whose arrays exceed max_texel_elements() falls back to storage buffers.
  bool texel_loads() const { return texel_loads_; }
  const std::vector<DeviceReport>& devices() const { return reports_; }
  // Whether the raster shadow-map pipeline can run (else shadows are ray traced), and why not.
  bool raster() const { return raster_; }
  // A CPU implementation (lavapipe): not a GPU.
  bool cpu_device() const { return cpu_device_; }
  const std::string& raster_note() const { return raster_note_; }
  // VK_KHR_dynamic_rendering entry points (when raster()).
  PFN_vkCmdBeginRenderingKHR begin_rendering() const { return begin_rendering_; }
  PFN_vkCmdEndRenderingKHR end_rendering() const { return end_rendering_; }
  // Messages the validation layer reported (warnings and errors), in order.
  const std::vector<std::string>& validation_messages() const { return messages_; }
  uint32_t memory_type(uint32_t bits, VkMemoryPropertyFlags flags) const;
  // Destroys a pipeline no command buffer in flight uses. On lavapipe the pipeline is kept
  // until the device is destroyed: lavapipe 22.3 frees destroyed pipelines on its queue thread
  // after it signals the submission's fence, with the same (unsynchronised) gallium context
  // that vkCreate*Pipelines and vkCreate/DestroyImageView use on the calling thread, so a
  // pipeline destroyed between two frames races the next frame's set-up (docs/DESIGN.md,
  // "lavapipe").
  void destroy_pipeline(VkPipeline pipeline) const;
  size_t retired_pipelines() const {
    std::lock_guard<std::mutex> lock(retired_mutex_);
    return retired_.size();
  }

  // True when a Vulkan instance can be created and has a usable compute device.
  static bool available(std::string* why = nullptr);

 private:
  static VKAPI_ATTR VkBool32 VKAPI_CALL on_message(VkDebugUtilsMessageSeverityFlagBitsEXT,
                                                   VkDebugUtilsMessageTypeFlagsEXT,
                                                   const VkDebugUtilsMessengerCallbackDataEXT*,
                                                   void*);
  VkInstance instance_ = VK_NULL_HANDLE;
  VkSurfaceKHR surface_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  uint32_t family_ = 0;
  float timestamp_period_ = 1;
  uint32_t subgroup_size_ = 1;
  uint32_t max_texels_ = 0;
  bool texel_loads_ = false;
  bool raster_ = false, cpu_device_ = false;
  std::string raster_note_;
  PFN_vkCmdBeginRenderingKHR begin_rendering_ = nullptr;
  PFN_vkCmdEndRenderingKHR end_rendering_ = nullptr;
  std::string name_;
  std::vector<DeviceReport> reports_;
  std::vector<std::string> messages_;
  VkPhysicalDeviceMemoryProperties memory_{};
  mutable std::mutex retired_mutex_;
  mutable std::vector<VkPipeline> retired_;  // (lavapipe) destroyed with the device
};

// A storage buffer (also usable as a uniform texel buffer). Device-local buffers are filled
// and read through a staging copy.
// One image layout transition (and memory dependency) over `range`.
void image_barrier(VkCommandBuffer cmd, VkImage image, const VkImageSubresourceRange& range, VkImageLayout from,
                   VkImageLayout to, VkAccessFlags src_access, VkAccessFlags dst_access,
                   VkPipelineStageFlags src_stages, VkPipelineStageFlags dst_stages);

class Buffer {
 public:
  Buffer(const Context& ctx, VkDeviceSize size, bool host_visible);
  ~Buffer();
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  VkBuffer handle() const { return buffer_; }
  VkDeviceSize size() const { return size_; }
  // Blocking; an offset needs a host-visible buffer.
  void upload(const void* data, VkDeviceSize bytes, VkDeviceSize offset = 0);
  // The same, `fill` writing the `bytes` straight into the mapped (staging) memory: no host
  // copy of data that is made only to be uploaded.
  void upload_fill(VkDeviceSize bytes, const std::function<void(void*)>& fill, VkDeviceSize offset = 0);
  void download(void* data, VkDeviceSize bytes) const;  // blocking
  // Blocking: `use` reads the first `bytes` in place (the mapped memory of a host-visible
  // buffer, else a staging copy), valid only during the call.
  void read(VkDeviceSize bytes, const std::function<void(const void*)>& use) const;
  // A view of the whole buffer as texels of `format` (made once per format, owned here);
  // throws when the buffer has more texels than the device's maxTexelBufferElements.
  VkBufferView texel_view(VkFormat format) const;

 private:
  const Context& ctx_;
  mutable std::vector<std::pair<VkFormat, VkBufferView>> views_;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkDeviceSize size_ = 0;
  bool host_visible_ = false;
};

// A compute pipeline over `bindings` buffers (binding i = i), optionally an array of `images`
// combined image samplers at binding `bindings`, and a push-constant block. Binding i is a
// storage buffer, or a uniform texel buffer of format texels[i] where texels has an entry
// other than VK_FORMAT_UNDEFINED (CPU implementations gather texels in SIMD but load storage
// buffers lane by lane).
class ComputePipeline {
 public:
  // Bindings 0..bindings-1 are storage buffers, except those whose `texels` entry names a
  // format (uniform texel buffers of it) and those whose bit is set in `uniforms` (uniform
  // buffers); `images` combined image samplers follow at binding `bindings`.
  ComputePipeline(const Context& ctx, const uint32_t* spirv, size_t words, uint32_t bindings,
                  uint32_t push_bytes, const char* name, uint32_t images = 0,
                  std::vector<VkFormat> texels = {}, uint32_t uniforms = 0);
  ~ComputePipeline();
  ComputePipeline(const ComputePipeline&) = delete;
  ComputePipeline& operator=(const ComputePipeline&) = delete;
  // A descriptor set bound to these buffers (in binding order), owned by the pipeline. The
  // pipeline's pool holds kMaxSets sets and never frees one: bind once per buffer set (at
  // set-up) and `rebind` a set whose buffers change; a bind past the pool's size throws (the
  // limit is enforced here, so it fails alike on drivers that do not enforce it).
  static constexpr uint32_t kMaxSets = 32;
  VkDescriptorSet bind(const std::vector<const Buffer*>& buffers);
  // Points an existing set of this pipeline at other buffers (no set allocated); the set must
  // not be in use by a command buffer in flight.
  void rebind(VkDescriptorSet set, const std::vector<const Buffer*>& buffers) const;
  uint32_t sets_allocated() const { return sets_; }
  // Points element `element` of the set's image array at `view` (in SHADER_READ_ONLY_OPTIMAL).
  void set_image(VkDescriptorSet set, uint32_t element, VkImageView view, VkSampler sampler) const;
  void dispatch(VkCommandBuffer cmd, VkDescriptorSet set, const void* push, uint32_t groups) const;
  // The same with the shader specialized: constant_id i takes spec[i] (32-bit constants).
  // Each distinct `spec` is compiled once, on first use, and kept: the driver folds the
  // constants, so code a variant cannot reach costs it nothing (CPU devices run both sides
  // of every branch, masked).
  void dispatch(VkCommandBuffer cmd, VkDescriptorSet set, const void* push, uint32_t groups,
                const std::vector<uint32_t>& spec) const;
  // Specialized variants compiled so far.
  size_t variants() const { return variants_.size(); }
  // Whether the variant for `spec` is compiled; compiles it now (no dispatch), so a later
  // dispatch does not wait for it (a viewer warms the variants it expects while idle).
  bool has_variant(const std::vector<uint32_t>& spec) const { return spec.empty() || variants_.count(spec) > 0; }
  void warm(const std::vector<uint32_t>& spec) const;
  const char* name() const { return name_; }

 private:
  const Context& ctx_;
  const char* name_;
  uint32_t bindings_, push_bytes_, images_;
  std::vector<VkFormat> texels_;
  VkShaderModule module_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
  VkDescriptorPool pool_ = VK_NULL_HANDLE;
  uint32_t uniforms_ = 0;
  uint32_t sets_ = 0;  // allocated from pool_
  mutable std::map<std::vector<uint32_t>, VkPipeline> variants_;
  VkPipeline create(const std::vector<uint32_t>& spec) const;
  VkDescriptorType type(uint32_t binding) const;
  void record(VkCommandBuffer cmd, VkPipeline pipeline, VkDescriptorSet set, const void* push, uint32_t groups) const;
};

// A depth image of `layers` square layers (D32_SFLOAT), rendered to as a layered depth
// attachment and read by compute shaders (texelFetch), with one 2D-array view of all layers.
class DepthLayers {
 public:
  DepthLayers(const Context& ctx, uint32_t size, uint32_t layers);
  ~DepthLayers();
  DepthLayers(const DepthLayers&) = delete;
  DepthLayers& operator=(const DepthLayers&) = delete;
  VkImage image() const { return image_; }
  VkImageView view() const { return view_; }       // every layer, for sampling
  VkImageView layer_view(uint32_t i) const { return layer_views_[i]; }  // one, to render into
  uint32_t size() const { return size_; }
  uint32_t layers() const { return layers_; }
  // Layout transitions (whole image): before rendering (`keep`: from after the last
  // rendering, contents kept; else contents discarded) and after it, for reading in compute
  // shaders.
  void to_attachment(VkCommandBuffer cmd, bool keep) const;
  void to_shader_read(VkCommandBuffer cmd) const;
  // UNDEFINED to SHADER_READ_ONLY_OPTIMAL without rendering (a placeholder; any queue).
  void to_placeholder(VkCommandBuffer cmd) const;

 private:
  void transition(VkCommandBuffer cmd, VkImageLayout from, VkImageLayout to, VkAccessFlags src_access,
                  VkAccessFlags dst_access, VkPipelineStageFlags src_stages, VkPipelineStageFlags dst_stages) const;
  const Context& ctx_;
  VkImage image_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkImageView view_ = VK_NULL_HANDLE;
  std::vector<VkImageView> layer_views_;
  uint32_t size_, layers_;
};

// A nearest-texel, clamp-to-edge sampler (texelFetch ignores it; descriptors need one).
class Sampler {
 public:
  explicit Sampler(const Context& ctx);
  ~Sampler();
  Sampler(const Sampler&) = delete;
  Sampler& operator=(const Sampler&) = delete;
  VkSampler handle() const { return sampler_; }

 private:
  const Context& ctx_;
  VkSampler sampler_ = VK_NULL_HANDLE;
};

// Streaming bandwidth as the device sees it: median of `repeats` copies of a `bytes`-sized
// device-local buffer, timed with GPU timestamps; returns bytes moved (read + write) per second.
double measure_copy_bandwidth(const Context& ctx, size_t bytes, int repeats);
// The fastest a compute shader on this device streams memory in: median of `repeats` passes
// of stream.comp over `bytes` (16-byte loads, through texel buffers where the context reads
// that way); returns bytes read per second. On CPU devices (lavapipe) this is well below the
// copy bandwidth: shader loads are per-lane gathers.
double measure_shader_read_bandwidth(const Context& ctx, size_t bytes, int repeats);

// Records one command buffer, submits it and waits. Timestamps mark named stages.
class Commands {
 public:
  explicit Commands(const Context& ctx, uint32_t max_timestamps = 32);
  ~Commands();
  Commands(const Commands&) = delete;
  Commands& operator=(const Commands&) = delete;
  VkCommandBuffer begin();
  VkCommandBuffer handle() const { return cmd_; }
  // Declares what the work recorded next reads and writes (storage buffers; dispatches, fills
  // and copies) and records the compute/transfer barrier it needs: when it reads or writes a
  // buffer written since the last barrier, or writes one read since then. Dispatches that write
  // disjoint parts of one buffer are declared as one pass.
  void pass(std::initializer_list<const Buffer*> reads, std::initializer_list<const Buffer*> writes);
  void barrier();  // compute-to-compute memory barrier (pass() records them where needed)
  void timestamp(const char* label);
  void submit_and_wait();
  // (label, milliseconds since the previous timestamp) after submit_and_wait.
  std::vector<std::pair<std::string, double>> timings() const;

 private:
  const Context& ctx_;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  VkQueryPool queries_ = VK_NULL_HANDLE;
  uint32_t max_ = 0;
  std::vector<std::string> labels_;
  std::vector<uint64_t> stamps_;
  std::unordered_set<VkBuffer> written_, read_;  // since the last barrier
};

}  // namespace relight::gpu
