// LD_PRELOAD shim for the golden harness: passes RELIGHT_EMBREE_CONFIG (e.g. "isa=avx2") to
// rtcNewDevice, so one host runs relight with the ray-tracing kernels another host's CPU would
// select (Embree dispatches on the CPU: AVX-512, AVX2 + FMA, or SSE/AVX without FMA, and their
// rounding differs). tests/golden_test.sh uses it to measure the goldens' spread across hosts when
// it regenerates them, and tests/golden_selftest.sh to check an AVX2 host's renders against them.
// Without the variable it changes nothing.
#include <dlfcn.h>

#include <cstdio>
#include <cstdlib>

extern "C" void* rtcNewDevice(const char* config) {
  using NewDevice = void* (*)(const char*);
  static NewDevice real = reinterpret_cast<NewDevice>(dlsym(RTLD_NEXT, "rtcNewDevice"));
  if (!real) {
    std::fprintf(stderr, "embree_config_shim: rtcNewDevice not found after the shim\n");
    std::abort();
  }
  const char* forced = std::getenv("RELIGHT_EMBREE_CONFIG");
  return real(forced && *forced ? forced : config);
}
