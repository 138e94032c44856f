#pragma once
// What the frame engine's tests share: the Cornell box at a small film with its transfer (built
// in place: the ray tracer refers to the scene), and a Vulkan context with the validation layers
// on (null where there is no device: the GPU tests skip).
#include <memory>
#include <string>

#include "gpu/vulkan.h"
#include "scene/raytracer.h"
#include "test_util.h"
#include "transfer/precompute.h"

namespace relight::test {

struct CornellBox {
  // A w x h film; `gather` samples, `paths` final-gather paths a pixel, 8 per gather sample, K = 64.
  CornellBox(int w, int h, int gather, int paths)
      : scene(load_scene(source_dir() + "/scenes/cornell_box.json", {w, h, 0})), rt(scene) {
    PrecomputeSettings ps;
    ps.gather_count = gather;
    ps.paths = paths;
    ps.gather_paths = 8;
    ps.coeffs = 64;
    t = precompute(rt, ps, 0, UINT32_MAX, false);
  }
  Scene scene;
  RayTracer rt;
  Transfer t;
};

inline std::unique_ptr<gpu::Context> validated_context() {
  std::string why;
  if (!gpu::Context::available(&why)) return nullptr;
  gpu::ContextOptions o;
  o.validation = true;
  return std::make_unique<gpu::Context>(o);
}

}  // namespace relight::test
