#include "gpu/vulkan.h"

#include "common.h"
#include "stream.spv.h"
#include "stream_texel.spv.h"

#include <algorithm>
#include <cstring>

namespace relight::gpu {

namespace {
const char* result_name(VkResult r) {
  switch (r) {
    case VK_SUCCESS: return "VK_SUCCESS";
    case VK_NOT_READY: return "VK_NOT_READY";
    case VK_TIMEOUT: return "VK_TIMEOUT";
    case VK_INCOMPLETE: return "VK_INCOMPLETE";
    case VK_ERROR_OUT_OF_HOST_MEMORY: return "VK_ERROR_OUT_OF_HOST_MEMORY";
    case VK_ERROR_OUT_OF_DEVICE_MEMORY: return "VK_ERROR_OUT_OF_DEVICE_MEMORY";
    case VK_ERROR_INITIALIZATION_FAILED: return "VK_ERROR_INITIALIZATION_FAILED";
    case VK_ERROR_DEVICE_LOST: return "VK_ERROR_DEVICE_LOST";
    case VK_ERROR_MEMORY_MAP_FAILED: return "VK_ERROR_MEMORY_MAP_FAILED";
    case VK_ERROR_LAYER_NOT_PRESENT: return "VK_ERROR_LAYER_NOT_PRESENT";
    case VK_ERROR_EXTENSION_NOT_PRESENT: return "VK_ERROR_EXTENSION_NOT_PRESENT";
    case VK_ERROR_FEATURE_NOT_PRESENT: return "VK_ERROR_FEATURE_NOT_PRESENT";
    case VK_ERROR_INCOMPATIBLE_DRIVER: return "VK_ERROR_INCOMPATIBLE_DRIVER";
    case VK_ERROR_TOO_MANY_OBJECTS: return "VK_ERROR_TOO_MANY_OBJECTS";
    default: return "VkResult";
  }
}
}  // namespace

void check(VkResult result, const char* call) {
  if (result != VK_SUCCESS)
    throw Error(std::string("Vulkan: ") + call + " failed: " + result_name(result) + " (" +
                std::to_string(static_cast<int>(result)) + ")");
}

VKAPI_ATTR VkBool32 VKAPI_CALL Context::on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                   VkDebugUtilsMessageTypeFlagsEXT,
                                                   const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                   void* user) {
  if (severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT)
    static_cast<Context*>(user)->messages_.push_back(data && data->pMessage ? data->pMessage : "?");
  return VK_FALSE;
}

Context::Context(const ContextOptions& options) {
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "relight";
  // Vulkan 1.2 with extensions: as 1.3 instances, lavapipe (Mesa 22) writes timestamps without
  // waiting for earlier dispatches, which would make every --stats figure wrong.
  app.apiVersion = VK_API_VERSION_1_2;
  std::vector<const char*> layers, extensions;
  if (options.validation) {
    uint32_t n = 0;
    vkEnumerateInstanceLayerProperties(&n, nullptr);
    std::vector<VkLayerProperties> props(n);
    vkEnumerateInstanceLayerProperties(&n, props.data());
    bool found = false;
    for (const auto& p : props) found |= std::strcmp(p.layerName, "VK_LAYER_KHRONOS_validation") == 0;
    if (!found) throw Error("Vulkan: validation requested but VK_LAYER_KHRONOS_validation is not installed");
    layers.push_back("VK_LAYER_KHRONOS_validation");
    extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  }
  // With validation, synchronization validation too: a missing barrier between passes
  // (Commands::pass) is reported like any other validation error.
  for (const std::string& e : options.instance_extensions) extensions.push_back(e.c_str());
  VkValidationFeatureEnableEXT sync = VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT;
  VkValidationFeaturesEXT features{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
  features.enabledValidationFeatureCount = 1;
  features.pEnabledValidationFeatures = &sync;
  VkInstanceCreateInfo ici{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  if (options.validation) ici.pNext = &features;
  ici.pApplicationInfo = &app;
  ici.enabledLayerCount = static_cast<uint32_t>(layers.size());
  ici.ppEnabledLayerNames = layers.data();
  ici.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  ici.ppEnabledExtensionNames = extensions.data();
  RELIGHT_VK(vkCreateInstance(&ici, nullptr, &instance_));
  if (options.validation) {
    VkDebugUtilsMessengerCreateInfoEXT mci{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    mci.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    mci.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                      VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    mci.pfnUserCallback = &Context::on_message;
    mci.pUserData = this;
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
    if (!create) throw Error("Vulkan: vkCreateDebugUtilsMessengerEXT is not available");
    RELIGHT_VK(create(instance_, &mci, nullptr, &messenger_));
  }
  if (options.make_surface) {
    surface_ = options.make_surface(instance_);
    if (!surface_) throw Error("Vulkan: no window surface");
  }

  // Device selection: every device gets a verdict; discrete GPUs beat integrated beat CPU.
  uint32_t count = 0;
  RELIGHT_VK(vkEnumeratePhysicalDevices(instance_, &count, nullptr));
  std::vector<VkPhysicalDevice> devices(count);
  RELIGHT_VK(vkEnumeratePhysicalDevices(instance_, &count, devices.data()));
  int best_score = -1;
  size_t best = 0;
  for (size_t i = 0; i < devices.size(); ++i) {
    VkPhysicalDeviceProperties p;
    vkGetPhysicalDeviceProperties(devices[i], &p);
    DeviceReport r;
    r.name = p.deviceName;
    uint32_t nq = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(devices[i], &nq, nullptr);
    std::vector<VkQueueFamilyProperties> qf(nq);
    vkGetPhysicalDeviceQueueFamilyProperties(devices[i], &nq, qf.data());
    int family = -1;
    // A queue that also does graphics (the raster shadow maps), else any compute queue.
    // (Presenting to a window: that queue must also present to its surface.)
    auto presents = [&](uint32_t q) {
      if (!surface_) return true;
      VkBool32 yes = VK_FALSE;
      return vkGetPhysicalDeviceSurfaceSupportKHR(devices[i], q, surface_, &yes) == VK_SUCCESS && yes;
    };
    for (uint32_t q = 0; q < nq; ++q)
      if ((qf[q].queueFlags & VK_QUEUE_COMPUTE_BIT) && (qf[q].queueFlags & VK_QUEUE_GRAPHICS_BIT) && family < 0 &&
          presents(q))
        family = static_cast<int>(q);
    if (!surface_)
      for (uint32_t q = 0; q < nq; ++q)
        if ((qf[q].queueFlags & VK_QUEUE_COMPUTE_BIT) && family < 0) family = static_cast<int>(q);
    VkPhysicalDeviceSubgroupProperties sub{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES};
    VkPhysicalDeviceProperties2 p2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
    p2.pNext = &sub;
    vkGetPhysicalDeviceProperties2(devices[i], &p2);
    const bool subgroups = (sub.supportedStages & VK_SHADER_STAGE_COMPUTE_BIT) &&
                           (sub.supportedOperations & VK_SUBGROUP_FEATURE_ARITHMETIC_BIT) &&
                           sub.subgroupSize >= 1 && sub.subgroupSize <= RELIGHT_MAX_SUBGROUP;
    int score = -1;
    if (p.apiVersion < VK_API_VERSION_1_2) {
      r.reason = "rejected: Vulkan " + std::to_string(VK_VERSION_MAJOR(p.apiVersion)) + "." +
                 std::to_string(VK_VERSION_MINOR(p.apiVersion)) + " < 1.2";
    } else if (family < 0) {
      r.reason = surface_ ? "rejected: no graphics and compute queue that presents to the window" : "rejected: no compute queue";
    } else if (!subgroups) {
      r.reason = "rejected: no subgroup arithmetic in compute shaders (subgroup size " +
                 std::to_string(sub.subgroupSize) + ")";
    } else if (!options.device.empty() && r.name.find(options.device) == std::string::npos) {
      r.reason = "rejected: name does not contain '" + options.device + "'";
    } else {
      score = p.deviceType == VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU     ? 3
              : p.deviceType == VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU ? 2
              : p.deviceType == VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU    ? 1
                                                                       : 0;
      r.reason = "usable";
    }
    reports_.push_back(r);
    if (score > best_score) {
      best_score = score;
      best = i;
      family_ = static_cast<uint32_t>(family);
      subgroup_size_ = sub.subgroupSize;
    }
  }
  if (best_score < 0) {
    std::string why = devices.empty() ? "no Vulkan devices" : "";
    for (const auto& r : reports_) why += (why.empty() ? "" : "; ") + r.name + " " + r.reason;
    throw Error("Vulkan: no usable compute device (" + why + ")");
  }
  for (size_t i = 0; i < reports_.size(); ++i)
    if (i != best && reports_[i].reason == "usable") reports_[i].reason = "usable, not preferred";
  reports_[best].chosen = true;
  reports_[best].reason = "chosen";
  physical_ = devices[best];
  name_ = reports_[best].name;
  VkPhysicalDeviceProperties props;
  vkGetPhysicalDeviceProperties(physical_, &props);
  timestamp_period_ = props.limits.timestampPeriod;
  max_texels_ = props.limits.maxTexelBufferElements;
  cpu_device_ = props.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
  texel_loads_ = options.loads == Loads::Texels || (options.loads == Loads::Auto && cpu_device_);
  vkGetPhysicalDeviceMemoryProperties(physical_, &memory_);

  // Raster shadow maps need a graphics queue and dynamic rendering (1.3; each layer of a
  // light's depth array is its own rendering, so no gl_Layer from vertex shaders); without them
  // shadows are ray traced.
  uint32_t next = 0;
  vkEnumerateDeviceExtensionProperties(physical_, nullptr, &next, nullptr);
  std::vector<VkExtensionProperties> exts(next);
  vkEnumerateDeviceExtensionProperties(physical_, nullptr, &next, exts.data());
  bool has_dynamic_rendering = false;
  for (const auto& e : exts) has_dynamic_rendering |= std::strcmp(e.extensionName, VK_KHR_DYNAMIC_RENDERING_EXTENSION_NAME) == 0;
  VkPhysicalDeviceDynamicRenderingFeaturesKHR f13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DYNAMIC_RENDERING_FEATURES_KHR};
  VkPhysicalDeviceFeatures2 f2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  if (has_dynamic_rendering) f2.pNext = &f13;
  vkGetPhysicalDeviceFeatures2(physical_, &f2);
  uint32_t nq = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physical_, &nq, nullptr);
  std::vector<VkQueueFamilyProperties> qf(nq);
  vkGetPhysicalDeviceQueueFamilyProperties(physical_, &nq, qf.data());
  if (!(qf[family_].queueFlags & VK_QUEUE_GRAPHICS_BIT))
    raster_note_ = "no queue with graphics and compute";
  else if (!has_dynamic_rendering || !f13.dynamicRendering)
    raster_note_ = "no VK_KHR_dynamic_rendering";
  raster_ = raster_note_.empty();
  if (raster_) raster_note_ = "raster shadow maps";
  VkPhysicalDeviceDynamicRenderingFeaturesKHR e13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DYNAMIC_RENDERING_FEATURES_KHR};
  const char* raster_ext = VK_KHR_DYNAMIC_RENDERING_EXTENSION_NAME;
  VkPhysicalDeviceFeatures2 e2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  if (raster_) {
    e13.dynamicRendering = VK_TRUE;
    e2.pNext = &e13;
  }

  float priority = 1;
  VkDeviceQueueCreateInfo qci{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  qci.queueFamilyIndex = family_;
  qci.queueCount = 1;
  qci.pQueuePriorities = &priority;
  VkDeviceCreateInfo dci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  dci.pNext = raster_ ? &e2 : nullptr;
  dci.queueCreateInfoCount = 1;
  dci.pQueueCreateInfos = &qci;
  std::vector<const char*> device_extensions;
  if (raster_) device_extensions.push_back(raster_ext);
  if (surface_) {
    bool swapchain = false;
    for (const auto& e : exts) swapchain |= std::strcmp(e.extensionName, VK_KHR_SWAPCHAIN_EXTENSION_NAME) == 0;
    if (!swapchain) throw Error("Vulkan: " + name_ + " has no VK_KHR_swapchain: it cannot show a window");
    device_extensions.push_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);
  }
  dci.enabledExtensionCount = static_cast<uint32_t>(device_extensions.size());
  dci.ppEnabledExtensionNames = device_extensions.data();
  RELIGHT_VK(vkCreateDevice(physical_, &dci, nullptr, &device_));
  if (raster_) {
    begin_rendering_ = reinterpret_cast<PFN_vkCmdBeginRenderingKHR>(vkGetDeviceProcAddr(device_, "vkCmdBeginRenderingKHR"));
    end_rendering_ = reinterpret_cast<PFN_vkCmdEndRenderingKHR>(vkGetDeviceProcAddr(device_, "vkCmdEndRenderingKHR"));
    if (!begin_rendering_ || !end_rendering_) {
      raster_ = false;
      raster_note_ = "no vkCmdBeginRenderingKHR";
    }
  }
  vkGetDeviceQueue(device_, family_, 0, &queue_);
  VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pci.queueFamilyIndex = family_;
  RELIGHT_VK(vkCreateCommandPool(device_, &pci, nullptr, &pool_));
}

void Context::destroy_pipeline(VkPipeline pipeline) const {
  if (!pipeline) return;
  if (!cpu_device_) {
    vkDestroyPipeline(device_, pipeline, nullptr);
    return;
  }
  std::lock_guard<std::mutex> lock(retired_mutex_);
  retired_.push_back(pipeline);
}

Context::~Context() {
  if (device_) {
    vkDeviceWaitIdle(device_);
    // (After the last submission: lavapipe frees them once its queue thread has stopped.)
    for (VkPipeline p : retired_) vkDestroyPipeline(device_, p, nullptr);
    if (pool_) vkDestroyCommandPool(device_, pool_, nullptr);
    vkDestroyDevice(device_, nullptr);
  }
  if (surface_) vkDestroySurfaceKHR(instance_, surface_, nullptr);
  if (messenger_) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(instance_, messenger_, nullptr);
  }
  if (instance_) vkDestroyInstance(instance_, nullptr);
}

bool Context::available(std::string* why) {
  try {
    Context c;
    return true;
  } catch (const Error& e) {
    if (why) *why = e.what();
    return false;
  }
}

uint32_t Context::memory_type(uint32_t bits, VkMemoryPropertyFlags flags) const {
  for (uint32_t i = 0; i < memory_.memoryTypeCount; ++i)
    if ((bits & (1u << i)) && (memory_.memoryTypes[i].propertyFlags & flags) == flags) return i;
  throw Error("Vulkan: no memory type with the required properties");
}

Buffer::Buffer(const Context& ctx, VkDeviceSize size, bool host_visible)
    : ctx_(ctx), size_(std::max<VkDeviceSize>(size, 16)), host_visible_(host_visible) {
  VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  bci.size = size_;
  bci.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT |
              VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT | VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_INDEX_BUFFER_BIT |
              VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  bci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  RELIGHT_VK(vkCreateBuffer(ctx.device(), &bci, nullptr, &buffer_));
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(ctx.device(), buffer_, &req);
  VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  mai.allocationSize = req.size;
  mai.memoryTypeIndex = ctx.memory_type(
      req.memoryTypeBits, host_visible ? VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT
                                       : VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  RELIGHT_VK(vkAllocateMemory(ctx.device(), &mai, nullptr, &memory_));
  RELIGHT_VK(vkBindBufferMemory(ctx.device(), buffer_, memory_, 0));
}

Buffer::~Buffer() {
  for (auto& v : views_) vkDestroyBufferView(ctx_.device(), v.second, nullptr);
  if (buffer_) vkDestroyBuffer(ctx_.device(), buffer_, nullptr);
  if (memory_) vkFreeMemory(ctx_.device(), memory_, nullptr);
}

namespace {
VkDeviceSize texel_bytes(VkFormat format) {
  switch (format) {
    case VK_FORMAT_R32_UINT:
    case VK_FORMAT_R32_SFLOAT: return 4;
    case VK_FORMAT_R32G32_UINT: return 8;
    case VK_FORMAT_R32G32B32A32_UINT:
    case VK_FORMAT_R32G32B32A32_SFLOAT: return 16;
    default: throw Error("Vulkan: unsupported texel buffer format " + std::to_string(format));
  }
}
}  // namespace

VkBufferView Buffer::texel_view(VkFormat format) const {
  for (auto& v : views_)
    if (v.first == format) return v.second;
  const VkDeviceSize texel = texel_bytes(format), count = size_ / texel;
  if (count > ctx_.max_texel_elements())
    throw Error("Vulkan: buffer of " + std::to_string(count) + " texels exceeds the device's maxTexelBufferElements (" +
                std::to_string(ctx_.max_texel_elements()) + ")");
  VkBufferViewCreateInfo vi{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
  vi.buffer = buffer_;
  vi.format = format;
  vi.offset = 0;
  vi.range = count * texel;
  VkBufferView view;
  RELIGHT_VK(vkCreateBufferView(ctx_.device(), &vi, nullptr, &view));
  views_.emplace_back(format, view);
  return view;
}

namespace {
// Copies between a buffer and a temporary host-visible staging buffer.
void staged_copy(const Context& ctx, VkBuffer src, VkBuffer dst, VkDeviceSize bytes) {
  Commands cmd(ctx, 0);
  VkCommandBuffer cb = cmd.begin();
  VkBufferCopy region{0, 0, bytes};
  vkCmdCopyBuffer(cb, src, dst, 1, &region);
  cmd.submit_and_wait();
}
}  // namespace

void Buffer::upload(const void* data, VkDeviceSize bytes, VkDeviceSize offset) {
  upload_fill(bytes, [&](void* p) { std::memcpy(p, data, bytes); }, offset);
}

void Buffer::upload_fill(VkDeviceSize bytes, const std::function<void(void*)>& fill, VkDeviceSize offset) {
  if (offset + bytes > size_) throw Error("Vulkan: upload larger than the buffer");
  if (bytes == 0) return;
  if (host_visible_) {
    void* p;
    RELIGHT_VK(vkMapMemory(ctx_.device(), memory_, offset, bytes, 0, &p));
    fill(p);
    vkUnmapMemory(ctx_.device(), memory_);
    return;
  }
  if (offset != 0) throw Error("Vulkan: offset uploads need a host-visible buffer");
  Buffer staging(ctx_, bytes, true);
  staging.upload_fill(bytes, fill);
  staged_copy(ctx_, staging.handle(), buffer_, bytes);
}

void Buffer::download(void* data, VkDeviceSize bytes) const {
  read(bytes, [&](const void* p) { std::memcpy(data, p, bytes); });
}

void Buffer::read(VkDeviceSize bytes, const std::function<void(const void*)>& use) const {
  if (bytes > size_) throw Error("Vulkan: download larger than the buffer");
  if (bytes == 0) return;
  if (host_visible_) {
    void* p;
    RELIGHT_VK(vkMapMemory(ctx_.device(), memory_, 0, bytes, 0, &p));
    try {
      use(p);
    } catch (...) {
      vkUnmapMemory(ctx_.device(), memory_);
      throw;
    }
    vkUnmapMemory(ctx_.device(), memory_);
    return;
  }
  Buffer staging(ctx_, bytes, true);
  staged_copy(ctx_, buffer_, staging.handle(), bytes);
  staging.read(bytes, use);
}

ComputePipeline::ComputePipeline(const Context& ctx, const uint32_t* spirv, size_t words,
                                 uint32_t bindings, uint32_t push_bytes, const char* name, uint32_t images,
                                 std::vector<VkFormat> texels, uint32_t uniforms)
    : ctx_(ctx),
      name_(name),
      bindings_(bindings),
      push_bytes_(push_bytes),
      images_(images),
      texels_(std::move(texels)),
      uniforms_(uniforms) {
  texels_.resize(bindings, VK_FORMAT_UNDEFINED);
  for (uint32_t i = 0; i < bindings; ++i)
    if ((uniforms >> i & 1u) && texels_[i] != VK_FORMAT_UNDEFINED)
      throw Error(std::string("Vulkan: ") + name + ": binding " + std::to_string(i) + " is both uniform and texel");
  VkShaderModuleCreateInfo smi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  smi.codeSize = words * 4;
  smi.pCode = spirv;
  RELIGHT_VK(vkCreateShaderModule(ctx.device(), &smi, nullptr, &module_));
  std::vector<VkDescriptorSetLayoutBinding> b(bindings);
  for (uint32_t i = 0; i < bindings; ++i)
    b[i] = {i, type(i), 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
  if (images)
    b.push_back({bindings, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, images, VK_SHADER_STAGE_COMPUTE_BIT, nullptr});
  VkDescriptorSetLayoutCreateInfo dli{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  dli.bindingCount = static_cast<uint32_t>(b.size());
  dli.pBindings = b.data();
  RELIGHT_VK(vkCreateDescriptorSetLayout(ctx.device(), &dli, nullptr, &set_layout_));
  VkPushConstantRange range{VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes};
  VkPipelineLayoutCreateInfo pli{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  pli.setLayoutCount = 1;
  pli.pSetLayouts = &set_layout_;
  pli.pushConstantRangeCount = push_bytes ? 1 : 0;
  pli.pPushConstantRanges = &range;
  RELIGHT_VK(vkCreatePipelineLayout(ctx.device(), &pli, nullptr, &layout_));
  pipeline_ = create({});
  constexpr uint32_t kSets = kMaxSets;
  uint32_t texel_count = 0, uniform_count = 0;
  for (uint32_t i = 0; i < bindings; ++i) {
    texel_count += type(i) == VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
    uniform_count += type(i) == VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
  }
  std::vector<VkDescriptorPoolSize> ps;
  if (bindings > texel_count + uniform_count)
    ps.push_back({VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kSets * (bindings - texel_count - uniform_count)});
  if (texel_count) ps.push_back({VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, kSets * texel_count});
  if (uniform_count) ps.push_back({VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, kSets * uniform_count});
  if (images) ps.push_back({VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, kSets * images});
  VkDescriptorPoolCreateInfo dpi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  dpi.maxSets = kSets;
  dpi.poolSizeCount = static_cast<uint32_t>(ps.size());
  dpi.pPoolSizes = ps.data();
  RELIGHT_VK(vkCreateDescriptorPool(ctx.device(), &dpi, nullptr, &pool_));
}

VkDescriptorType ComputePipeline::type(uint32_t i) const {
  if (uniforms_ >> i & 1u) return VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
  return texels_[i] == VK_FORMAT_UNDEFINED ? VK_DESCRIPTOR_TYPE_STORAGE_BUFFER : VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
}

VkPipeline ComputePipeline::create(const std::vector<uint32_t>& spec) const {
  std::vector<VkSpecializationMapEntry> entries(spec.size());
  for (uint32_t i = 0; i < spec.size(); ++i) entries[i] = {i, 4 * i, 4};
  VkSpecializationInfo si{static_cast<uint32_t>(entries.size()), entries.data(), spec.size() * 4, spec.data()};
  VkComputePipelineCreateInfo cpi{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  cpi.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO, nullptr, 0, VK_SHADER_STAGE_COMPUTE_BIT,
               module_, "main", spec.empty() ? nullptr : &si};
  cpi.layout = layout_;
  VkPipeline p;
  RELIGHT_VK(vkCreateComputePipelines(ctx_.device(), VK_NULL_HANDLE, 1, &cpi, nullptr, &p));
  return p;
}

ComputePipeline::~ComputePipeline() {
  VkDevice d = ctx_.device();
  for (auto& [spec, p] : variants_) ctx_.destroy_pipeline(p);
  if (pool_) vkDestroyDescriptorPool(d, pool_, nullptr);
  ctx_.destroy_pipeline(pipeline_);
  if (layout_) vkDestroyPipelineLayout(d, layout_, nullptr);
  if (set_layout_) vkDestroyDescriptorSetLayout(d, set_layout_, nullptr);
  if (module_) vkDestroyShaderModule(d, module_, nullptr);
}

VkDescriptorSet ComputePipeline::bind(const std::vector<const Buffer*>& buffers) {
  if (buffers.size() != bindings_)
    throw Error(std::string("Vulkan: ") + name_ + ": expected " + std::to_string(bindings_) + " buffers");
  if (sets_ >= kMaxSets)
    throw Error(std::string("Vulkan: ") + name_ + ": all " + std::to_string(kMaxSets) +
                " descriptor sets of its pool are in use (bind once and rebind)");
  VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  ai.descriptorPool = pool_;
  ai.descriptorSetCount = 1;
  ai.pSetLayouts = &set_layout_;
  VkDescriptorSet set;
  RELIGHT_VK(vkAllocateDescriptorSets(ctx_.device(), &ai, &set));
  ++sets_;
  rebind(set, buffers);
  return set;
}

void ComputePipeline::rebind(VkDescriptorSet set, const std::vector<const Buffer*>& buffers) const {
  if (buffers.size() != bindings_)
    throw Error(std::string("Vulkan: ") + name_ + ": expected " + std::to_string(bindings_) + " buffers");
  std::vector<VkDescriptorBufferInfo> infos(bindings_);
  std::vector<VkBufferView> views(bindings_);
  std::vector<VkWriteDescriptorSet> writes(bindings_);
  for (uint32_t i = 0; i < bindings_; ++i) {
    if (texels_[i] != VK_FORMAT_UNDEFINED) {
      views[i] = buffers[i]->texel_view(texels_[i]);
      writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, nullptr, set, i, 0, 1,
                   VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, nullptr, nullptr, &views[i]};
      continue;
    }
    infos[i] = {buffers[i]->handle(), 0, VK_WHOLE_SIZE};
    writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, nullptr, set, i, 0, 1, type(i), nullptr, &infos[i], nullptr};
  }
  vkUpdateDescriptorSets(ctx_.device(), bindings_, writes.data(), 0, nullptr);
}

void ComputePipeline::set_image(VkDescriptorSet set, uint32_t element, VkImageView view, VkSampler sampler) const {
  if (element >= images_) throw Error(std::string("Vulkan: ") + name_ + ": image element out of range");
  VkDescriptorImageInfo info{sampler, view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
  VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, nullptr, set, bindings_, element, 1,
                         VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, &info, nullptr, nullptr};
  vkUpdateDescriptorSets(ctx_.device(), 1, &w, 0, nullptr);
}

DepthLayers::DepthLayers(const Context& ctx, uint32_t size, uint32_t layers)
    : ctx_(ctx), size_(size), layers_(layers) {
  VkImageCreateInfo ici{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  ici.imageType = VK_IMAGE_TYPE_2D;
  ici.format = VK_FORMAT_D32_SFLOAT;
  ici.extent = {size, size, 1};
  ici.mipLevels = 1;
  ici.arrayLayers = layers;
  ici.samples = VK_SAMPLE_COUNT_1_BIT;
  ici.tiling = VK_IMAGE_TILING_OPTIMAL;
  ici.usage = VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT;
  ici.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  ici.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  RELIGHT_VK(vkCreateImage(ctx.device(), &ici, nullptr, &image_));
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(ctx.device(), image_, &req);
  VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  mai.allocationSize = req.size;
  mai.memoryTypeIndex = ctx.memory_type(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  RELIGHT_VK(vkAllocateMemory(ctx.device(), &mai, nullptr, &memory_));
  RELIGHT_VK(vkBindImageMemory(ctx.device(), image_, memory_, 0));
  VkImageViewCreateInfo vci{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
  vci.image = image_;
  vci.viewType = VK_IMAGE_VIEW_TYPE_2D_ARRAY;
  vci.format = VK_FORMAT_D32_SFLOAT;
  vci.subresourceRange = {VK_IMAGE_ASPECT_DEPTH_BIT, 0, 1, 0, layers};
  RELIGHT_VK(vkCreateImageView(ctx.device(), &vci, nullptr, &view_));
  vci.viewType = VK_IMAGE_VIEW_TYPE_2D;
  layer_views_.resize(layers, VK_NULL_HANDLE);
  for (uint32_t i = 0; i < layers; ++i) {
    vci.subresourceRange = {VK_IMAGE_ASPECT_DEPTH_BIT, 0, 1, i, 1};
    RELIGHT_VK(vkCreateImageView(ctx.device(), &vci, nullptr, &layer_views_[i]));
  }
}

DepthLayers::~DepthLayers() {
  for (VkImageView v : layer_views_)
    if (v) vkDestroyImageView(ctx_.device(), v, nullptr);
  if (view_) vkDestroyImageView(ctx_.device(), view_, nullptr);
  if (image_) vkDestroyImage(ctx_.device(), image_, nullptr);
  if (memory_) vkFreeMemory(ctx_.device(), memory_, nullptr);
}

void image_barrier(VkCommandBuffer cmd, VkImage image, const VkImageSubresourceRange& range, VkImageLayout from,
                   VkImageLayout to, VkAccessFlags src_access, VkAccessFlags dst_access,
                   VkPipelineStageFlags src_stages, VkPipelineStageFlags dst_stages) {
  VkImageMemoryBarrier b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
  b.srcAccessMask = src_access;
  b.dstAccessMask = dst_access;
  b.oldLayout = from;
  b.newLayout = to;
  b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image;
  b.subresourceRange = range;
  vkCmdPipelineBarrier(cmd, src_stages, dst_stages, 0, 0, nullptr, 0, nullptr, 1, &b);
}

void DepthLayers::transition(VkCommandBuffer cmd, VkImageLayout from, VkImageLayout to, VkAccessFlags src_access,
                             VkAccessFlags dst_access, VkPipelineStageFlags src_stages,
                             VkPipelineStageFlags dst_stages) const {
  image_barrier(cmd, image_, {VK_IMAGE_ASPECT_DEPTH_BIT, 0, 1, 0, layers_}, from, to, src_access, dst_access,
                src_stages, dst_stages);
}

void DepthLayers::to_attachment(VkCommandBuffer cmd, bool keep) const {
  transition(cmd, keep ? VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL : VK_IMAGE_LAYOUT_UNDEFINED,
             VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL, VK_ACCESS_SHADER_READ_BIT,
             VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
             VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
             VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT);
}

void DepthLayers::to_shader_read(VkCommandBuffer cmd) const {
  transition(cmd, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL,
             VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT, VK_ACCESS_SHADER_READ_BIT,
             VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT);
}

void DepthLayers::to_placeholder(VkCommandBuffer cmd) const {
  transition(cmd, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, 0, VK_ACCESS_SHADER_READ_BIT,
             VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT);
}

Sampler::Sampler(const Context& ctx) : ctx_(ctx) {
  VkSamplerCreateInfo sci{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
  sci.magFilter = sci.minFilter = VK_FILTER_NEAREST;
  sci.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
  sci.addressModeU = sci.addressModeV = sci.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  sci.maxLod = 0;
  RELIGHT_VK(vkCreateSampler(ctx.device(), &sci, nullptr, &sampler_));
}

Sampler::~Sampler() {
  if (sampler_) vkDestroySampler(ctx_.device(), sampler_, nullptr);
}

void ComputePipeline::dispatch(VkCommandBuffer cmd, VkDescriptorSet set, const void* push,
                               uint32_t groups) const {
  record(cmd, pipeline_, set, push, groups);
}

void ComputePipeline::dispatch(VkCommandBuffer cmd, VkDescriptorSet set, const void* push, uint32_t groups,
                               const std::vector<uint32_t>& spec) const {
  if (spec.empty()) return dispatch(cmd, set, push, groups);
  auto it = variants_.find(spec);
  if (it == variants_.end()) it = variants_.emplace(spec, create(spec)).first;
  record(cmd, it->second, set, push, groups);
}

void ComputePipeline::warm(const std::vector<uint32_t>& spec) const {
  if (!has_variant(spec)) variants_.emplace(spec, create(spec));
}

void ComputePipeline::record(VkCommandBuffer cmd, VkPipeline pipeline, VkDescriptorSet set, const void* push,
                             uint32_t groups) const {
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout_, 0, 1, &set, 0, nullptr);
  if (push_bytes_) vkCmdPushConstants(cmd, layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes_, push);
  if (groups) vkCmdDispatch(cmd, groups, 1, 1);
}

Commands::Commands(const Context& ctx, uint32_t max_timestamps) : ctx_(ctx), max_(max_timestamps) {
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = ctx.pool();
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  RELIGHT_VK(vkAllocateCommandBuffers(ctx.device(), &ai, &cmd_));
  VkFenceCreateInfo fi{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  RELIGHT_VK(vkCreateFence(ctx.device(), &fi, nullptr, &fence_));
  if (max_) {
    VkQueryPoolCreateInfo qi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
    qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
    qi.queryCount = max_;
    RELIGHT_VK(vkCreateQueryPool(ctx.device(), &qi, nullptr, &queries_));
  }
}

Commands::~Commands() {
  if (queries_) vkDestroyQueryPool(ctx_.device(), queries_, nullptr);
  if (fence_) vkDestroyFence(ctx_.device(), fence_, nullptr);
  if (cmd_) vkFreeCommandBuffers(ctx_.device(), ctx_.pool(), 1, &cmd_);
}

VkCommandBuffer Commands::begin() {
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  RELIGHT_VK(vkBeginCommandBuffer(cmd_, &bi));
  labels_.clear();
  if (queries_) vkCmdResetQueryPool(cmd_, queries_, 0, max_);
  return cmd_;
}

void Commands::pass(std::initializer_list<const Buffer*> reads, std::initializer_list<const Buffer*> writes) {
  bool hazard = false;
  for (const Buffer* b : reads) hazard |= written_.count(b->handle()) > 0;  // read after write
  for (const Buffer* b : writes)
    hazard |= written_.count(b->handle()) > 0 || read_.count(b->handle()) > 0;  // write after write / read
  if (hazard) barrier();
  for (const Buffer* b : reads) read_.insert(b->handle());
  for (const Buffer* b : writes) written_.insert(b->handle());
}

void Commands::barrier() {
  written_.clear();
  read_.clear();
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT |
                    VK_ACCESS_TRANSFER_WRITE_BIT;
  vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &mb, 0,
                       nullptr, 0, nullptr);
}

void Commands::timestamp(const char* label) {
  if (!queries_ || labels_.size() >= max_) return;
  vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, static_cast<uint32_t>(labels_.size()));
  labels_.push_back(label);
}

void Commands::submit_and_wait() {
  RELIGHT_VK(vkEndCommandBuffer(cmd_));
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd_;
  RELIGHT_VK(vkResetFences(ctx_.device(), 1, &fence_));
  RELIGHT_VK(vkQueueSubmit(ctx_.queue(), 1, &si, fence_));
  RELIGHT_VK(vkWaitForFences(ctx_.device(), 1, &fence_, VK_TRUE, UINT64_MAX));
  stamps_.assign(labels_.size(), 0);
  if (!labels_.empty())
    RELIGHT_VK(vkGetQueryPoolResults(ctx_.device(), queries_, 0, static_cast<uint32_t>(labels_.size()),
                                     stamps_.size() * 8, stamps_.data(), 8,
                                     VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
}

std::vector<std::pair<std::string, double>> Commands::timings() const {
  std::vector<std::pair<std::string, double>> out;
  for (size_t i = 1; i < stamps_.size(); ++i)
    out.emplace_back(labels_[i], (stamps_[i] - stamps_[i - 1]) * ctx_.timestamp_period_ns() * 1e-6);
  return out;
}

namespace {
// Median over `repeats` submissions (after one to warm up) of `bytes_moved` per second of the
// work `record` puts between two timestamps; 0 when no submission timed.
double median_rate(const Context& ctx, int repeats, double bytes_moved, const std::function<void(Commands&, int)>& record) {
  std::vector<double> rates;
  for (int r = 0; r < repeats + 1; ++r) {
    Commands cmd(ctx, 4);
    cmd.begin();
    record(cmd, r);
    cmd.submit_and_wait();
    const double ms = cmd.timings().at(0).second;
    if (r > 0 && ms > 0) rates.push_back(bytes_moved / (ms * 1e-3));
  }
  if (rates.empty()) return 0;
  std::sort(rates.begin(), rates.end());
  return rates[rates.size() / 2];
}
}  // namespace

double measure_copy_bandwidth(const Context& ctx, size_t bytes, int repeats) {
  Buffer a(ctx, bytes, false), b(ctx, bytes, false);
  return median_rate(ctx, repeats, 2.0 * static_cast<double>(bytes), [&](Commands& cmd, int r) {
    if (r == 0) {  // the source's contents, once (memory never written may all map one zero page)
      cmd.pass({}, {&a});
      vkCmdFillBuffer(cmd.handle(), a.handle(), 0, VK_WHOLE_SIZE, 0x3c003c00u);
      cmd.pass({&a}, {&b});
    }
    cmd.timestamp("start");
    VkBufferCopy region{0, 0, bytes};
    vkCmdCopyBuffer(cmd.handle(), a.handle(), b.handle(), 1, &region);
    cmd.timestamp("copy");
  });
}

double measure_shader_read_bandwidth(const Context& ctx, size_t bytes, int repeats) {
  static_assert(sizeof(StreamPush) == 16);
  constexpr uint32_t kPerLane = 16;  // the best of 1-1024 on lavapipe (grid-strided)
  const bool texel = ctx.texel_loads();
  size_t texels = bytes / 16;
  if (texel) texels = std::min<size_t>(texels, ctx.max_texel_elements());
  const uint32_t groups = static_cast<uint32_t>(texels / (size_t(RELIGHT_WG) * kPerLane));
  if (groups == 0) return 0;
  texels = size_t(groups) * RELIGHT_WG * kPerLane;
  Buffer in(ctx, texels * 16, false), out(ctx, size_t(groups) * RELIGHT_WG * 4, false);
  ComputePipeline pipe = texel ? ComputePipeline(ctx, kStreamTexelSpv, sizeof(kStreamTexelSpv) / 4, 2,
                                                 sizeof(StreamPush), "stream (texels)", 0,
                                                 {VK_FORMAT_R32G32B32A32_UINT, VK_FORMAT_UNDEFINED})
                               : ComputePipeline(ctx, kStreamSpv, sizeof(kStreamSpv) / 4, 2, sizeof(StreamPush),
                                                 "stream");
  VkDescriptorSet set = pipe.bind({&in, &out});
  const StreamPush push{kPerLane, 0, 0, 0};
  return median_rate(ctx, repeats, static_cast<double>(texels) * 16, [&](Commands& cmd, int r) {
    if (r == 0) {  // the input's contents, once (before the warm-up pass, which is not counted)
      cmd.pass({}, {&in});
      vkCmdFillBuffer(cmd.handle(), in.handle(), 0, VK_WHOLE_SIZE, 0x3c003c00u);
    }
    cmd.pass({&in}, {&out});
    cmd.timestamp("start");
    pipe.dispatch(cmd.handle(), set, &push, groups);
    cmd.timestamp("read");
  });
}

}  // namespace relight::gpu
