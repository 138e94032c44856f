// The reproducer behind tests/sanitizers/lsan.supp's validation-layer entry (not built by
// default; no relight code): instance with VK_LAYER_KHRONOS_validation and synchronization
// validation, a device, a command pool, one command buffer allocated and freed, everything
// destroyed in order. With the layer's 1.3.239 (Debian bookworm) LeakSanitizer reports 5
// indirect leaks (3280 bytes) from libVkLayer_khronos_validation.so; with "nosync" as the
// argument (validation without synchronization validation) it reports none. Build and run:
//   g++ -fsanitize=address -fno-omit-frame-pointer tests/sanitizers/vvl_sync_leak.cpp \
//     -o /tmp/vvl_sync_leak -lvulkan
//   scripts/sanitize_run.sh build-asan/sanitizers/keep_loaded.so /tmp/vvl_sync_leak
// (through sanitize_run.sh, which keeps the layer loaded so the leak names it; it also passes
// the suppression, so set LSAN_OPTIONS=suppressions=/dev/null to see the leak).
#include <vulkan/vulkan.h>

#include <cstdio>
#include <cstring>
#include <vector>

#define CHECK(x)                                          \
  do {                                                    \
    if (VkResult r = (x)) {                               \
      std::fprintf(stderr, "%s: VkResult %d\n", #x, r);   \
      return 1;                                           \
    }                                                     \
  } while (0)

int main(int argc, char** argv) {
  const bool sync = !(argc > 1 && std::strcmp(argv[1], "nosync") == 0);
  const char* layer = "VK_LAYER_KHRONOS_validation";
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.apiVersion = VK_API_VERSION_1_2;
  VkValidationFeatureEnableEXT enable = VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT;
  VkValidationFeaturesEXT features{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
  features.enabledValidationFeatureCount = 1;
  features.pEnabledValidationFeatures = &enable;
  VkInstanceCreateInfo ici{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ici.pNext = sync ? &features : nullptr;
  ici.pApplicationInfo = &app;
  ici.enabledLayerCount = 1;
  ici.ppEnabledLayerNames = &layer;
  VkInstance instance;
  CHECK(vkCreateInstance(&ici, nullptr, &instance));
  uint32_t n = 0;
  CHECK(vkEnumeratePhysicalDevices(instance, &n, nullptr));
  if (n == 0) return 1;
  std::vector<VkPhysicalDevice> physical(n);
  CHECK(vkEnumeratePhysicalDevices(instance, &n, physical.data()));
  const float priority = 1;
  VkDeviceQueueCreateInfo qci{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  qci.queueCount = 1;
  qci.pQueuePriorities = &priority;
  VkDeviceCreateInfo dci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  dci.queueCreateInfoCount = 1;
  dci.pQueueCreateInfos = &qci;
  VkDevice device;
  CHECK(vkCreateDevice(physical[0], &dci, nullptr, &device));
  VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  VkCommandPool pool;
  CHECK(vkCreateCommandPool(device, &pci, nullptr, &pool));
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = pool;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  VkCommandBuffer cb;
  CHECK(vkAllocateCommandBuffers(device, &ai, &cb));
  vkFreeCommandBuffers(device, pool, 1, &cb);
  vkDestroyCommandPool(device, pool, nullptr);
  vkDestroyDevice(device, nullptr);
  vkDestroyInstance(instance, nullptr);
  std::puts(sync ? "done (synchronization validation on)" : "done (synchronization validation off)");
  return 0;
}
