#include "ui/viewport.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace relight::ui {

namespace {


uint8_t to_byte(float v) {
  if (!(v > 0)) return 0;  // (NaN too)
  if (v >= 1) return 255;
  return static_cast<uint8_t>(std::lround(v * 255.0f));
}

// Black, red, yellow, white over [0, 0.1].
Vec3 heat(float e) {
  const float t = std::clamp(e / 0.1f, 0.0f, 1.0f) * 3;
  return {std::clamp(t, 0.0f, 1.0f), std::clamp(t - 1, 0.0f, 1.0f), std::clamp(t - 2, 0.0f, 1.0f)};
}

int first_channel(const Image& frame, const char* name) {
  const int c = frame.channel(name);
  if (c < 0) throw Error(std::string("viewport: the frame has no ") + name + " channel");
  return c;
}

}  // namespace

std::vector<float> truncation_error(const Transfer& t) {
  const size_t pixels = size_t(t.view.width) * t.view.height;
  std::vector<double> dropped(pixels, 0), total(pixels, 0);
  for (const RowInfo& r : t.F.info) {
    if (r.target >= pixels) continue;
    const double e = double(r.norm) * r.norm;
    dropped[r.target] += e * std::max(0.0, 1.0 - double(r.kept));
    total[r.target] += e;
  }
  std::vector<float> out(pixels, 0);
  for (size_t p = 0; p < pixels; ++p)
    if (total[p] > 0) out[p] = static_cast<float>(std::sqrt(dropped[p] / total[p]));
  return out;
}

void frame_to_bgra(const Image& frame, Aov aov, float exposure, const Display* display,
                   const std::vector<float>& error, std::vector<uint8_t>& bgra) {
  const size_t pixels = size_t(frame.width) * frame.height, nc = size_t(frame.nc());
  const int cov = first_channel(frame, "A");
  std::vector<float> rgb(3 * pixels);
  bool through_display = display != nullptr;
  float scale = std::exp2(exposure);
  int c0 = 0;
  switch (aov) {
    case Aov::Beauty: c0 = first_channel(frame, "R"); break;
    case Aov::Direct: c0 = first_channel(frame, "direct.R"); break;
    case Aov::Indirect: c0 = first_channel(frame, "indirect.R"); break;
    case Aov::Env: c0 = first_channel(frame, "env.R"); break;
    case Aov::Albedo:
      c0 = first_channel(frame, "albedo.R");
      scale = 1;
      break;
    case Aov::Normals:
      c0 = first_channel(frame, "N.X");
      through_display = false;
      break;
    case Aov::Error: through_display = false; break;
  }
  for (size_t p = 0; p < pixels; ++p) {
    const float* px = &frame.data[p * nc];
    Vec3 v;
    if (aov == Aov::Error)
      v = heat(p < error.size() ? error[p] : 0.0f);
    else if (aov == Aov::Normals)
      v = px[cov] > 0 ? Vec3(px[c0], px[c0 + 1], px[c0 + 2]) * 0.5f + Vec3(0.5f) : Vec3(0);
    else
      v = Vec3(px[c0], px[c0 + 1], px[c0 + 2]) * scale;
    rgb[3 * p] = v.x, rgb[3 * p + 1] = v.y, rgb[3 * p + 2] = v.z;
  }
  if (through_display) display->apply(rgb);
  bgra.resize(4 * pixels);
  for (size_t p = 0; p < pixels; ++p) {
    bgra[4 * p + 0] = to_byte(rgb[3 * p + 2]);
    bgra[4 * p + 1] = to_byte(rgb[3 * p + 1]);
    bgra[4 * p + 2] = to_byte(rgb[3 * p + 0]);
    bgra[4 * p + 3] = 255;
  }
}

std::optional<Pick> pick(const ViewSamples& view, int x, int y) {
  if (x < 0 || y < 0 || x >= view.width || y >= view.height || view.spp <= 0) return std::nullopt;
  const size_t first = (size_t(y) * view.width + x) * view.spp;
  int best = -1;
  float best_d = INFINITY;
  for (int s = 0; s < view.spp; ++s) {
    const ViewSample& v = view.samples[first + s];
    if (v.background()) continue;
    float d = 0;
    if (!view.film.empty()) {
      const Vec2 f = view.film[first + s];
      d = (f.x - (x + 0.5f)) * (f.x - (x + 0.5f)) + (f.y - (y + 0.5f)) * (f.y - (y + 0.5f));
    }
    if (d < best_d) best_d = d, best = s;
  }
  if (best < 0) return std::nullopt;
  const ViewSample& v = view.samples[first + best];
  return Pick{v.p, v.ns, v.prim};
}

PixelInfo inspect(const Image& frame, const ViewSamples& view, const Scene& scene, const std::vector<float>& error,
                  int x, int y) {
  PixelInfo info;
  info.x = x, info.y = y;
  if (x < 0 || y < 0 || x >= frame.width || y >= frame.height) return info;
  auto rgb = [&](const char* name) {
    const int c = frame.channel(name);
    return c < 0 ? Vec3(0) : Vec3(frame.at(x, y, c), frame.at(x, y, c + 1), frame.at(x, y, c + 2));
  };
  info.beauty = rgb("R");
  info.direct = rgb("direct.R");
  info.indirect = rgb("indirect.R");
  info.albedo = rgb("albedo.R");
  info.normal = rgb("N.X");
  const int z = frame.channel("Z");
  if (z >= 0) info.depth = frame.at(x, y, z);
  const size_t p = size_t(y) * frame.width + x;
  if (p < error.size()) info.error = error[p];
  if (const auto hit = pick(view, x, y)) {
    info.surface = true;
    info.position = hit->position;
    info.shading_normal = hit->normal;
    info.triangle = hit->triangle;
    if (hit->triangle < scene.triangles.size()) info.material = scene.triangles[hit->triangle].material;
  }
  return info;
}

float camera_depth(const Camera& c, const Vec3& p) { return dot(p - c.position, c.forward); }

std::optional<Vec2> project(const Camera& c, int width, int height, const Vec3& p) {
  const Vec3 d = p - c.position;
  const float z = dot(d, c.forward);
  if (!(z > 0)) return std::nullopt;
  const float tan_half = std::tan(c.yfov * 0.5f), aspect = float(width) / float(height);
  const float sx = dot(d, c.right) / z, sy = dot(d, c.up) / z;
  // camera_ray: sx = (2 fx / w - 1) tan_half aspect, sy = (1 - 2 fy / h) tan_half.
  return Vec2{(sx / (tan_half * aspect) + 1) * 0.5f * float(width), (1 - sy / tan_half) * 0.5f * float(height)};
}

Vec3 unproject(const Camera& c, int width, int height, float x, float y, float depth) {
  const float tan_half = std::tan(c.yfov * 0.5f), aspect = float(width) / float(height);
  const float sx = (2 * x / float(width) - 1) * tan_half * aspect, sy = (1 - 2 * y / float(height)) * tan_half;
  return c.position + (c.forward + c.right * sx + c.up * sy) * depth;
}

}  // namespace relight::ui
