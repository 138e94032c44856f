#include "transfer/direct_lanes.h"

#include <cfloat>
#include <cmath>
#include <cstddef>

#include "scene/direct.h"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define RELIGHT_LANES_X86 1
#endif

namespace relight {

#ifdef RELIGHT_LANES_X86
namespace {

// Eight lanes of float and of their comparison masks (GCC's vector extensions: the operators act
// lane by lane, a comparison gives -1 or 0, `m ? a : b` selects lane by lane).
typedef float f8 __attribute__((vector_size(32)));
typedef int i8 __attribute__((vector_size(32)));
typedef uint32_t u8 __attribute__((vector_size(32)));
#define RELIGHT_LANES __attribute__((target("avx2"), always_inline)) inline
constexpr int kLanes = 8;

RELIGHT_LANES f8 splat(float v) { return f8{v, v, v, v, v, v, v, v}; }
RELIGHT_LANES f8 sel(i8 m, f8 a, f8 b) { return m ? a : b; }
RELIGHT_LANES f8 sqrt8(f8 v) { return reinterpret_cast<f8>(_mm256_sqrt_ps(reinterpret_cast<__m256>(v))); }
// std::max and std::min as the scalar text evaluates them, NaNs included:
// max(a, b) = a < b ? b : a, min(a, b) = b < a ? b : a.
RELIGHT_LANES f8 std_max(f8 a, f8 b) { return sel(a < b, b, a); }
RELIGHT_LANES f8 std_min(f8 a, f8 b) { return sel(b < a, b, a); }
RELIGHT_LANES f8 clamp01(f8 v) { return std_min(splat(1.0f), std_max(splat(0.0f), v)); }
RELIGHT_LANES f8 abs8(f8 v) {  // std::fabs: the sign bit cleared
  const i8 sign = {INT32_MIN, INT32_MIN, INT32_MIN, INT32_MIN, INT32_MIN, INT32_MIN, INT32_MIN, INT32_MIN};
  return reinterpret_cast<f8>(reinterpret_cast<i8>(v) & ~sign);
}

struct V3 {
  f8 x, y, z;
};
RELIGHT_LANES V3 sub(const V3& a, const V3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
RELIGHT_LANES V3 add(const V3& a, const V3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
RELIGHT_LANES V3 mul(const V3& a, const V3& b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
RELIGHT_LANES V3 mul(const V3& a, f8 s) { return {a.x * s, a.y * s, a.z * s}; }
RELIGHT_LANES V3 neg(const V3& a) { return {-a.x, -a.y, -a.z}; }
RELIGHT_LANES V3 splat3(const Vec3& v) { return {splat(v.x), splat(v.y), splat(v.z)}; }
RELIGHT_LANES V3 sel3(i8 m, const V3& a, const V3& b) { return {sel(m, a.x, b.x), sel(m, a.y, b.y), sel(m, a.z, b.z)}; }
RELIGHT_LANES f8 dot(const V3& a, const V3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
RELIGHT_LANES f8 max_component(const V3& a) { return std_max(a.x, std_max(a.y, a.z)); }

// The points' members, read as three 8 x 8 blocks of the eight points' floats (columns 0-7, 8-15
// and 13-20), transposed (a gather per member cost most of the kernel's time on Zen 4).
static_assert(sizeof(DirectPoint) == 22 * sizeof(float) && offsetof(DirectPoint, p) == 0 &&
                  offsetof(DirectPoint, ng) == 12 && offsetof(DirectPoint, ns) == 24 &&
                  offsetof(DirectPoint, wo) == 36 &&
                  offsetof(DirectPoint, brdf) == 48 && offsetof(Brdf, diffuse) == 0 && offsetof(Brdf, f0) == 12 &&
                  offsetof(Brdf, f90) == 24 && offsetof(Brdf, spec_d) == 28 && offsetof(Brdf, alpha) == 32,
              "the blocks below read DirectPoint's floats by their place: p 0-2, ng 3-5, ns 6-8, wo 9-11, "
              "diffuse 12-14, f0 15-17, f90 18, spec_d 19, alpha 20");
// out[i] lane j = in[j] lane i.
RELIGHT_LANES void transpose8(const __m256 r[8], __m256 out[8]) {
  __m256 t[8], u[8];
  for (int j = 0; j < 8; j += 2)
    t[j] = _mm256_unpacklo_ps(r[j], r[j + 1]), t[j + 1] = _mm256_unpackhi_ps(r[j], r[j + 1]);
  for (int j = 0; j < 8; j += 4) {
    u[j] = _mm256_shuffle_ps(t[j], t[j + 2], 0x44), u[j + 1] = _mm256_shuffle_ps(t[j], t[j + 2], 0xee);
    u[j + 2] = _mm256_shuffle_ps(t[j + 1], t[j + 3], 0x44), u[j + 3] = _mm256_shuffle_ps(t[j + 1], t[j + 3], 0xee);
  }
  for (int i = 0; i < 4; ++i) {
    out[i] = _mm256_permute2f128_ps(u[i], u[i + 4], 0x20);
    out[i + 4] = _mm256_permute2f128_ps(u[i], u[i + 4], 0x31);
  }
}
// Where the points are read: packed DirectPoints, or view samples in place (samples[index[k]],
// id view_point_id(index[k])), whose first 21 floats are laid out as a DirectPoint's.
struct PackedPoints {
  const DirectPoint* pts;
  const float* row(size_t k) const { return reinterpret_cast<const float*>(pts + k); }
  uint32_t id(size_t k) const { return pts[k].id; }
  DirectPoint point(size_t k) const { return pts[k]; }
};
static_assert(offsetof(ViewSample, p) == 0 && offsetof(ViewSample, ng) == 12 && offsetof(ViewSample, ns) == 24 &&
                  offsetof(ViewSample, wo) == 36 && offsetof(ViewSample, diffuse) == 48 &&
                  offsetof(ViewSample, f0) == 60 && offsetof(ViewSample, f90) == 72 &&
                  offsetof(ViewSample, spec_d) == 76 && offsetof(ViewSample, alpha) == 80,
              "a view sample's first 21 floats are read as a DirectPoint's");
struct SamplePoints {
  const ViewSample* samples;
  const uint32_t* index;
  const float* row(size_t k) const { return reinterpret_cast<const float*>(samples + index[k]); }
  uint32_t id(size_t k) const { return view_point_id(index[k]); }
  DirectPoint point(size_t k) const { return direct_point(samples[index[k]], index[k]); }
};

// Columns o to o + 7 of points k to k + 7: block o's column i is member float o + i of each.
template <class Source>
RELIGHT_LANES void block8(const Source& src, size_t k, int o, f8 c[8]) {
  __m256 r[8], out[8];
  for (int j = 0; j < 8; ++j) r[j] = _mm256_loadu_ps(src.row(k + j) + o);
  transpose8(r, out);
  for (int i = 0; i < 8; ++i) c[i] = reinterpret_cast<f8>(out[i]);
}

// Eight points' members (block8's columns).
struct Points8 {
  V3 p, ng, ns, wo, diffuse, f0;
  f8 f90, spec_d, alpha;
  u8 id;
};
template <class Source>
RELIGHT_LANES void load8(const Source& src, size_t k, Points8& q) {
  f8 a[8], b[8], c[8];
  block8(src, k, 0, a), block8(src, k, 8, b), block8(src, k, 13, c);
  q.p = {a[0], a[1], a[2]}, q.ng = {a[3], a[4], a[5]}, q.ns = {a[6], a[7], b[0]}, q.wo = {b[1], b[2], b[3]};
  q.diffuse = {b[4], b[5], b[6]}, q.f0 = {c[2], c[3], c[4]};
  q.f90 = c[5], q.spec_d = c[6], q.alpha = c[7];
  alignas(32) uint32_t id[kLanes];
  for (int j = 0; j < kLanes; ++j) id[j] = src.id(k + j);
  q.id = reinterpret_cast<u8>(_mm256_load_si256(reinterpret_cast<const __m256i*>(id)));
}

// hash32 of shading_common.h, lane by lane.
RELIGHT_LANES u8 hash8(u8 x) {
  x ^= x >> 16u;
  x *= 0x7feb352du;
  x ^= x >> 15u;
  x *= 0x846ca68bu;
  x ^= x >> 16u;
  return x;
}
// An integer below 2^24 as a float (exact, as the scalar float(uint)).
RELIGHT_LANES f8 to_float(u8 x) { return __builtin_convertvector(reinterpret_cast<i8>(x), f8); }

// Eight points' unshadowed_light() of one sample (u0, u1) of l, each step as shading_common.h
// writes it. `fallback`: lanes whose half vector needs normalize()'s scaled path (a squared
// length outside the normal floats), left to the scalar text.
struct Lanes8 {
  V3 term, wi;
  f8 dist;
  i8 lit, fallback;
};
RELIGHT_LANES void shade8(const ShadedLight& l, const Points8& q, f8 u0, f8 u1, Lanes8& out) {
  const f8 zero = splat(0.0f), one = splat(1.0f);
  V3& wi = out.wi;
  f8& dist = out.dist;
  // sample_light
  V3 radiance;
  i8 ok;
  if (l.type == LIGHT_DIRECTIONAL) {
    wi = neg(splat3(l.direction));
    dist = splat(INFINITY);
    radiance = splat3(l.scaled);
    ok = zero == zero;
  } else if (l.type == LIGHT_RECT) {
    const V3 at = add(add(splat3(l.position), mul(splat3(l.rect_u), u0 - 0.5f)), mul(splat3(l.rect_v), u1 - 0.5f));
    const V3 d = sub(at, q.p);
    const f8 d2 = dot(d, d);
    ok = d2 > zero;
    dist = sqrt8(d2);
    wi = mul(d, one / dist);
    const f8 cos_l = -dot(wi, splat3(l.direction));
    ok &= !(cos_l <= zero);  // one-sided emitter
    const float area = length(cross(l.rect_u, l.rect_v));
    radiance = mul(splat3(l.scaled), cos_l * area / d2);
  } else {
    const V3 d = sub(splat3(l.position), q.p);
    const f8 d2 = dot(d, d);
    ok = d2 > zero;
    dist = sqrt8(d2);
    wi = mul(d, one / dist);  // (Vec3 / float multiplies by the reciprocal)
    f8 att = one;
    if (l.type == LIGHT_SPOT) {
      const float scale = 1.0f / std::max(1e-3f, l.cos_inner - l.cos_outer);
      const float offset = -l.cos_outer * scale;
      const f8 t = clamp01(dot(splat3(l.direction), neg(wi)) * scale + offset);
      att = t * t;
    }
    ok &= !(att <= zero);
    radiance = mul(splat3(l.scaled), att / d2);
  }
  const f8 rmax = max_component(radiance);
  ok &= rmax > zero && rmax <= splat(1e24f);
  // incident_light
  const f8 cos_i = dot(q.ns, wi);
  ok &= cos_i > zero && dot(q.ng, wi) > zero;
  // brdf_eval
  const f8 nol = cos_i, nov = dot(q.ns, q.wo);
  const i8 front = !(nol <= zero || nov <= zero);
  const i8 specular = q.f90 > zero || max_component(q.f0) > zero;
  const i8 lambert = q.spec_d == zero && !specular;
  V3 f = mul(q.diffuse, splat(kInvPi));  // the pure Lambert lanes' value
  i8 normal = zero == zero;
  // The lobe's terms where a lane is not pure Lambert (skipped where none is: the same bits).
  if (_mm256_movemask_ps(reinterpret_cast<__m256>(~lambert & front & ok)) != 0) {
    const V3 v = add(q.wo, wi);
    const f8 l2 = dot(v, v);
    normal = l2 >= splat(FLT_MIN) && l2 <= splat(FLT_MAX);
    const V3 h = mul(v, one / sqrt8(l2));
    const f8 voh = clamp01(dot(q.wo, h));
    const f8 x = one - voh, x2 = x * x, fw = x2 * x2 * x;
    const f8 share = one - q.spec_d * (splat(0.04f) + splat(0.96f) * fw);
    V3 g = mul(q.diffuse, splat(kInvPi) * share);
    const f8 a2 = q.alpha * q.alpha;
    const V3 F = add(q.f0, mul(sub(V3{q.f90, q.f90, q.f90}, q.f0), fw));
    const f8 noh = clamp01(dot(q.ns, h));
    const f8 dd = noh * noh * (a2 - one) + one;
    const f8 ggx = a2 / (splat(kPi) * dd * dd);
    const f8 gv = nol * sqrt8(nov * nov * (one - a2) + a2);
    const f8 gl = nov * sqrt8(nol * nol * (one - a2) + a2);
    const f8 s = gv + gl;
    const f8 vis = sel(s > zero, splat(0.5f) / s, zero);
    g = sel3(specular, add(g, mul(F, ggx * vis)), g);
    f = sel3(lambert, f, g);
  }
  f = sel3(front, f, V3{zero, zero, zero});
  // The scaled normalize() matters only where the lobe's terms are read; such a lane's f here
  // is from the wrong half vector, so it is left to the scalar text before f decides anything.
  out.fallback = ok & front & !lambert & !normal;
  ok &= !(max_component(f) <= zero);
  out.term = sel3(ok, mul(mul(f, radiance), cos_i), V3{zero, zero, zero});
  out.lit = ok;
}

static_assert(sizeof(Ray) == 8 * sizeof(float) && offsetof(Ray, org) == 0 && offsetof(Ray, dir) == 12 &&
                  offsetof(Ray, tmin) == 24 && offsetof(Ray, tmax) == 28,
              "a shadow ray is written as one row of eight floats");

template <class Source>
__attribute__((target("avx2"))) void shade_lanes(const ShadedLight& l, const LightLanes& how, const RayTracer& rt,
                                                 const Source& src, size_t n, Vec3* term, int32_t* slot, Ray* rays,
                                                 size_t& rays_n) {
  const f8 zero = splat(0.0f), eps = splat(rt.offset_epsilon());
  const bool rect = l.type == LIGHT_RECT;
  const uint32_t side = static_cast<uint32_t>(how.side), step = static_cast<uint32_t>(how.step),
                 pass = static_cast<uint32_t>(how.pass);
  const uint32_t strata = (side / step) * (side / step);
  const float kUnit = 5.9604644775390625e-8f;  // 2^-24, as light_jitter
  size_t k = 0;
  for (; k + kLanes <= n; k += kLanes) {
    Points8 q;
    load8(src, k, q);
    const u8 hid = rect ? hash8(q.id) : u8{};
    for (uint32_t s = 0; s < strata; ++s) {
      const uint32_t stratum = rect_pass_stratum(s, side, step, pass);
      f8 u0 = splat(0.5f), u1 = splat(0.5f);
      if (rect) {  // light_stratum: the jitter of light_jitter, placed in the stratum
        const u8 h = hash8(hid ^ hash32(how.light * 4096u + stratum));
        const f8 jx = to_float(h >> 8u) * kUnit, jy = to_float(hash8(h) >> 8u) * kUnit;
        u0 = (splat(static_cast<float>(stratum % side)) + jx) / static_cast<float>(side);
        u1 = (splat(static_cast<float>(stratum / side)) + jy) / static_cast<float>(side);
      }
      Lanes8 o;
      shade8(l, q, u0, u1, o);
      const unsigned fallback = static_cast<unsigned>(_mm256_movemask_ps(reinterpret_cast<__m256>(o.fallback)));
      // The terms, as Vec3s.
      alignas(32) float tx[kLanes], ty[kLanes], tz[kLanes];
      _mm256_store_ps(tx, reinterpret_cast<__m256>(o.term.x));
      _mm256_store_ps(ty, reinterpret_cast<__m256>(o.term.y));
      _mm256_store_ps(tz, reinterpret_cast<__m256>(o.term.z));
      for (int j = 0; j < kLanes; ++j) term[(k + j) * strata + s] = Vec3(tx[j], ty[j], tz[j]);
      const unsigned lit = static_cast<unsigned>(_mm256_movemask_ps(reinterpret_cast<__m256>(o.lit)));
      const unsigned traced = how.shadows ? lit : 0u;
      __m256 ray[8];
      if (traced & ~fallback) {
        // set_shadow_ray: RayTracer::offset (e = eps + max_abs(p) 1e-5, along ng towards wi's
        // side), tmin 0, tmax just short of the light (infinite for a directional light).
        const f8 e = eps + max_component(V3{abs8(q.p.x), abs8(q.p.y), abs8(q.p.z)}) * splat(1e-5f);
        const f8 off = sel(dot(o.wi, q.ng) >= zero, e, -e);
        const V3 org = add(q.p, mul(q.ng, off));
        const f8 inf = splat(INFINITY);
        const f8 tmax = sel(abs8(o.dist) == inf, inf, o.dist * splat(1 - 1e-4f));  // (std::isinf)
        const __m256 row[8] = {reinterpret_cast<__m256>(org.x),  reinterpret_cast<__m256>(org.y),
                               reinterpret_cast<__m256>(org.z),  reinterpret_cast<__m256>(o.wi.x),
                               reinterpret_cast<__m256>(o.wi.y), reinterpret_cast<__m256>(o.wi.z),
                               _mm256_setzero_ps(),              reinterpret_cast<__m256>(tmax)};
        transpose8(row, ray);
      }
      for (int j = 0; j < kLanes; ++j) {
        const size_t t = (k + j) * strata + s;
        if (fallback >> j & 1u) {
          light_term(l, how, stratum, false, rt, src.point(k + j), term[t], slot[t], rays, rays_n);
        } else if (traced >> j & 1u) {
          slot[t] = static_cast<int32_t>(rays_n);
          _mm256_storeu_ps(reinterpret_cast<float*>(&rays[rays_n++]), ray[j]);
        } else {
          slot[t] = -1;
        }
      }
    }
  }
  for (; k < n; ++k) {
    const DirectPoint q = src.point(k);
    for (uint32_t s = 0; s < strata; ++s)
      light_term(l, how, rect_pass_stratum(s, side, step, pass), false, rt, q, term[k * strata + s], slot[k * strata + s],
                  rays, rays_n);
  }
}

}  // namespace

bool direct_lanes_available() {
  static const bool ok = __builtin_cpu_supports("avx2");
  return ok;
}

namespace {
bool fits(const ShadedLight& l, const LightLanes& how) {
  return direct_lanes_available() && how.side >= 1 && how.step >= 1 && how.side % how.step == 0 &&
         (l.type == LIGHT_RECT || how.side == 1);
}
}  // namespace

bool light_lanes(const ShadedLight& l, const LightLanes& how, const RayTracer& rt, const DirectPoints& in, size_t n,
                 Vec3* term, int32_t* slot, Ray* rays, size_t& rays_n) {
  if (!fits(l, how)) return false;
  if (in.pts)
    shade_lanes(l, how, rt, PackedPoints{in.pts}, n, term, slot, rays, rays_n);
  else
    shade_lanes(l, how, rt, SamplePoints{in.samples, in.index}, n, term, slot, rays, rays_n);
  return true;
}

#else
bool direct_lanes_available() { return false; }
bool light_lanes(const ShadedLight&, const LightLanes&, const RayTracer&, const DirectPoints&, size_t, Vec3*, int32_t*,
                 Ray*, size_t&) {
  return false;
}
#endif

}  // namespace relight
