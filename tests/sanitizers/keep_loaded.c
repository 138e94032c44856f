// Preloaded (after libasan) into the sanitizer build's test processes by scripts/sanitize_run.sh.
//
// The Vulkan loader dlclose()s the driver (lavapipe, with libLLVM) and the layers
// (VK_LAYER_KHRONOS_validation, which the GPU tests enable, and the implicit
// VK_LAYER_MESA_device_select) at vkDestroyInstance. Once a library is unmapped LeakSanitizer
// no longer scans its globals, so every cache the library kept only through them is reported at
// exit as a leak, allocated from "<unknown module>" -- and no suppression can name a library
// that is gone. This opens each library named in RELIGHT_KEEP_LOADED (':'-separated) once more,
// with RTLD_NODELETE: the loader's own dlopen then gets the same handle, and its dlclose no
// longer unmaps it. That is what the loader's VK_LOADER_DISABLE_DYNAMIC_LIBRARY_UNLOADING=1 does
// for sanitizer runs (added to the loader in July 2023, KhronosGroup/Vulkan-Loader#1260);
// Debian bookworm's loader (1.3.239) predates it.
// RTLD_LOCAL: nothing is added to the global symbol scope (the validation layer exports
// vkGetInstanceProcAddr, which a preload of the layer itself would interpose on the loader's).
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

__attribute__((constructor)) static void relight_keep_loaded(void) {
  const char* list = getenv("RELIGHT_KEEP_LOADED");
  if (!list) return;
  char* names = strdup(list);
  if (!names) abort();
  for (char* save = NULL, *name = strtok_r(names, ":", &save); name;
       name = strtok_r(NULL, ":", &save)) {
    if (!dlopen(name, RTLD_LAZY | RTLD_LOCAL | RTLD_NODELETE)) {
      fprintf(stderr, "keep_loaded: %s\n", dlerror());
      abort();
    }
  }
  free(names);
}
