#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <fstream>

#include "core/error.h"
#include "gather/gather_samples.h"
#include "gather/view_samples.h"
#include "test_util.h"

namespace relight {
namespace {

Scene cornell(int w = 32, int h = 32) {
  return load_scene(test::source_dir() + "/scenes/cornell_box.json", {w, h, 0});
}

TEST(GatherSamples, AreasSumToTheSceneAreaAndCountIsExact) {
  Scene s = cornell();
  RayTracer rt(s);
  GatherOptions o;
  o.count = 2000;
  GatherSamples gs = make_gather_samples(rt, o);
  ASSERT_EQ(gs.samples.size(), 2000u);
  EXPECT_NEAR(gs.total_area() / s.total_area, 1.0, 1e-5);
  for (const auto& g : gs.samples) {
    EXPECT_GT(g.area, 0.0f);
    EXPECT_NEAR(length(g.n), 1.0f, 1e-4);
  }
}

TEST(GatherSamples, BlueNoiseSpacingOnAPlane) {
  test::TempDir dir;
  Scene s = load_scene(dir.write("s.json", R"({ "camera": { "position": [0, 3, 0.01], "target": [0, 0, 0], "fov": 60 },
    "film": { "width": 8, "height": 8 },
    "geometry": [ { "shape": "quad", "corners": [[-1, 0, -1], [-1, 0, 1], [1, 0, 1], [1, 0, -1]] } ] })"));
  RayTracer rt(s);
  GatherOptions o;
  o.count = 1024;
  GatherSamples gs = make_gather_samples(rt, o);
  // Nearest-neighbour distances: i.i.d. points have a 1st percentile near 0.1 r_max;
  // eliminated blue noise keeps even the closest pairs well apart.
  std::vector<float> nn;
  for (size_t i = 0; i < gs.samples.size(); ++i) {
    float best = INFINITY;
    for (size_t j = 0; j < gs.samples.size(); ++j)
      if (i != j) best = std::min(best, length(gs.samples[i].p - gs.samples[j].p));
    nn.push_back(best);
  }
  std::sort(nn.begin(), nn.end());
  EXPECT_GT(nn[nn.size() / 100], 0.5f * gs.spacing);
  // Away from the quad's edges, every sample stands for nearly the same area (a Voronoi-like
  // cell each): the spread is the blue-noise cell spread plus the probes' own noise.
  double sum = 0, sum2 = 0;
  int n = 0;
  for (const auto& g : gs.samples) {
    if (std::fabs(g.p.x) > 0.8f || std::fabs(g.p.z) > 0.8f) continue;
    sum += g.area, sum2 += double(g.area) * g.area, ++n;
  }
  double mean = sum / n, sd = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
  EXPECT_NEAR(mean, 4.0 / 1024, 0.1 * 4.0 / 1024);
  // i.i.d. points give a Voronoi-area spread near 0.53; measured here about 0.20.
  EXPECT_LT(sd / mean, 0.3) << "relative spread of interior areas";
}

TEST(GatherSamples, HierarchyPartitionsTheSamples) {
  Scene s = cornell();
  RayTracer rt(s);
  GatherOptions o;
  o.count = 777;  // not a power of two: an unbalanced tree
  GatherSamples gs = make_gather_samples(rt, o);
  ASSERT_EQ(gs.nodes.size(), 2 * 777u - 1);
  EXPECT_EQ(gs.nodes[0].first, 0u);
  EXPECT_EQ(gs.nodes[0].count, 777u);
  size_t leaves = 0;
  for (const auto& n : gs.nodes) {
    if (n.leaf()) {
      EXPECT_EQ(n.count, 1u);
      ++leaves;
      continue;
    }
    const auto& l = gs.nodes[n.left];
    const auto& r = gs.nodes[n.right];
    EXPECT_EQ(l.first, n.first);
    EXPECT_EQ(r.first, l.first + l.count);
    EXPECT_EQ(l.count + r.count, n.count);
  }
  EXPECT_EQ(leaves, 777u);
}

TEST(GatherSamples, SaveLoadAndPly) {
  test::TempDir dir;
  Scene s = cornell();
  RayTracer rt(s);
  GatherOptions o;
  o.count = 300;
  GatherSamples gs = make_gather_samples(rt, o);
  save_gather_samples(dir / "g.bin", gs);
  GatherSamples back = load_gather_samples(dir / "g.bin");
  ASSERT_EQ(back.samples.size(), gs.samples.size());
  EXPECT_EQ(std::memcmp(back.samples.data(), gs.samples.data(), gs.samples.size() * sizeof(GatherSample)), 0);
  EXPECT_EQ(back.nodes.size(), gs.nodes.size());
  write_gather_ply(dir / "g.ply", gs);
  std::ifstream ply(dir / "g.ply");
  std::string first;
  std::getline(ply, first);
  EXPECT_EQ(first, "ply");
  // Deterministic for a seed.
  GatherSamples again = make_gather_samples(rt, o);
  EXPECT_EQ(std::memcmp(again.samples.data(), gs.samples.data(), gs.samples.size() * sizeof(GatherSample)), 0);
}

TEST(ViewSamples, StratifiedDeepFramebufferRoundTrip) {
  test::TempDir dir;
  Scene s = cornell(16, 16);
  RayTracer rt(s);
  ViewSamples vs = make_view_samples(rt, 4, 0);
  ASSERT_EQ(vs.samples.size(), 16u * 16u * 4u);
  // Sub-samples of a pixel stay in the pixel and differ.
  for (int i = 0; i < 16 * 16; ++i) {
    int x = i % 16, y = i / 16;
    for (int k = 0; k < 4; ++k) {
      Vec2 f = vs.film[i * 4 + k];
      EXPECT_GE(f.x, x);
      EXPECT_LT(f.x, x + 1);
      EXPECT_GE(f.y, y);
      EXPECT_LT(f.y, y + 1);
    }
    EXPECT_NE(vs.film[i * 4].x, vs.film[i * 4 + 1].x);
  }
  // The closed box has no background from inside its opening... except around it: the camera
  // sees out of the open front only at the image border, so most samples hit.
  EXPECT_LT(vs.background_count(), vs.samples.size() / 4);
  for (const auto& v : vs.samples) {
    if (v.background()) continue;
    EXPECT_GT(dot(v.ng, v.wo), 0.0f);  // facing the camera
    EXPECT_GT(v.depth, 0.0f);
  }
  save_view_samples(dir / "v.bin", vs);
  ViewSamples back = load_view_samples(dir / "v.bin");
  ASSERT_EQ(back.samples.size(), vs.samples.size());
  EXPECT_EQ(std::memcmp(back.samples.data(), vs.samples.data(), vs.samples.size() * sizeof(ViewSample)), 0);
  // A truncated file is an error, not a crash.
  std::filesystem::resize_file(dir / "v.bin", 1000);
  EXPECT_THROW(load_view_samples(dir / "v.bin"), Error);
}

// Shading points: at the sample rate every surface sub-sample with weight 1; at the pixel rate
// one per pixel and triangle (its first sub-sample there), weighted by the sub-samples on it.
TEST(ViewSamples, ShadingPointsPerSampleAndPerPixel) {
  Scene s = cornell(16, 16);
  RayTracer rt(s);
  ViewSamples vs = make_view_samples(rt, 4, 0);
  const size_t pixels = 16 * 16;
  ShadingPoints all = shading_points(vs, ShadingRate::Sample), px = shading_points(vs, ShadingRate::Pixel);
  ASSERT_EQ(all.first.size(), pixels + 1);
  ASSERT_EQ(px.first.size(), pixels + 1);
  EXPECT_EQ(all.size(), vs.samples.size() - vs.background_count());
  EXPECT_LT(px.size(), all.size() / 2);  // most pixels lie on one triangle
  size_t split = 0;
  for (size_t p = 0; p < pixels; ++p) {
    float hits = 0;
    std::vector<uint32_t> prims;
    for (size_t k = 0; k < 4; ++k) {
      const ViewSample& v = vs.samples[p * 4 + k];
      if (v.background()) continue;
      hits += 1;
      if (std::find(prims.begin(), prims.end(), v.prim) == prims.end()) prims.push_back(v.prim);
    }
    EXPECT_EQ(all.first[p + 1] - all.first[p], hits);
    ASSERT_EQ(px.first[p + 1] - px.first[p], prims.size()) << "pixel " << p;
    float weights = 0;
    for (uint32_t k = px.first[p]; k < px.first[p + 1]; ++k) {
      const uint32_t i = px.sample[k];
      EXPECT_EQ(i / 4, p);
      EXPECT_EQ(vs.samples[i].prim, prims[k - px.first[p]]);  // the first sub-sample on it
      float on_prim = 0;
      for (size_t j = 0; j < 4; ++j) on_prim += vs.samples[p * 4 + j].prim == vs.samples[i].prim;
      EXPECT_EQ(px.weight[k], on_prim);
      weights += px.weight[k];
    }
    EXPECT_EQ(weights, hits);
    split += prims.size() > 1;
  }
  EXPECT_GT(split, 0u);  // edges between surfaces keep a point per surface
  for (float w : all.weight) EXPECT_EQ(w, 1.0f);
  // Surfaces: at the pixel rate each point; at the sample rate a pixel's points on one triangle,
  // consecutive, as many as the pixel rate has points (and in the same order of triangles).
  ASSERT_EQ(px.surfaces(), px.size());
  for (size_t g = 0; g <= px.size(); ++g) EXPECT_EQ(px.surface_first[g], g);
  ASSERT_EQ(all.surfaces(), px.size());
  EXPECT_EQ(all.surface_first.front(), 0u);
  EXPECT_EQ(all.surface_first.back(), all.size());
  std::vector<bool> seen(all.size(), false);
  for (size_t g = 0; g < all.surfaces(); ++g) {
    const uint32_t a = all.surface_first[g], b = all.surface_first[g + 1];
    ASSERT_LT(a, b) << "surface " << g << " is empty";
    const ViewSample& first = vs.samples[all.sample[a]];
    EXPECT_EQ(first.prim, vs.samples[px.sample[g]].prim) << "surface " << g;
    EXPECT_EQ(all.sample[a] / 4, px.sample[g] / 4) << "surface " << g << ": another pixel";
    EXPECT_EQ(static_cast<float>(b - a), px.weight[g]) << "surface " << g << ": every sub-sample on the triangle";
    for (uint32_t k = a; k < b; ++k) {
      EXPECT_EQ(vs.samples[all.sample[k]].prim, first.prim);
      EXPECT_EQ(all.sample[k] / 4, all.sample[a] / 4);
      seen[k] = true;
    }
  }
  EXPECT_EQ(std::count(seen.begin(), seen.end(), false), 0);
  EXPECT_EQ(parse_shading_rate("pixel", "", "--shading-rate"), ShadingRate::Pixel);
  EXPECT_STREQ(shading_rate_name(ShadingRate::Sample), "sample");
  try {
    parse_shading_rate("half", "s.json", "shadingRate");
    ADD_FAILURE() << "no error for 'half'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("s.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("shadingRate"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'half'"), std::string::npos) << e.what();
  }
}


// Specular chains: a near-mirror metal floor reflecting a Lambertian wall. Every floor
// sub-sample's chain ends on the wall where the mirror image of the camera ray meets it, with
// the metal's Fresnel as its throughput (folded into the end's BRDF) and the floor's F marked to
// gather its diffuse layer only; the wall's sub-samples and a floor too rough for the threshold
// have none; chains and dense samples survive a save and load.
Scene mirror_floor(const test::TempDir& dir, float roughness, int w = 24, int h = 16) {
  const std::string json = R"({ "camera": { "position": [0, 1, 2], "target": [0, 0.3, -1], "fov": 50 },
    "film": { "width": )" + std::to_string(w) + R"(, "height": )" + std::to_string(h) + R"( },
    "materials": { "mirror": { "baseColor": [0.9, 0.9, 0.9], "metallic": 1, "roughness": )" +
                           std::to_string(roughness) + R"( },
                   "wall": { "baseColor": [0.7, 0.6, 0.5], "roughness": 1, "specular": 0 } },
    "geometry": [ { "shape": "quad", "material": "mirror", "corners": [[-4, 0, -1], [-4, 0, 3], [4, 0, 3], [4, 0, -1]] },
                  { "shape": "quad", "material": "wall", "corners": [[-4, 0, -1], [4, 0, -1], [4, 4, -1], [-4, 4, -1]] } ] })";
  return load_scene(dir.write("mirror.json", json));
}

TEST(ViewSamples, SpecularChainsFollowANearMirrorToTheSurfaceItReflects) {
  test::TempDir dir;
  Scene s = mirror_floor(dir, 0.02f);
  RayTracer rt(s);
  const Vec3 cam = s.camera.position;
  ViewSamples vs = make_view_samples(rt, 4, 0, kDefaultChainRoughness);
  ASSERT_GT(vs.chains(), 100u);
  EXPECT_EQ(vs.samples.size(), vs.primaries() + vs.chains() + vs.dense());
  const std::vector<uint8_t> continued = vs.continued();
  const std::vector<uint32_t> pixel = vs.chain_pixels();
  size_t floor_samples = 0;
  for (size_t i = 0; i < vs.primaries(); ++i) {
    const ViewSample& v = vs.samples[i];
    if (v.background()) continue;
    const bool on_floor = v.p.y < 1e-3f && v.p.z > -1 + 1e-3f;
    floor_samples += on_floor;
    if (!on_floor) {
      EXPECT_EQ(continued[i], 0) << "sample " << i << " is not on the mirror";
    }
  }
  size_t chained = 0, off_lobe = 0;
  for (size_t k = 0; k < vs.chains(); ++k) {
    const uint32_t src = vs.chain_source[k];
    ASSERT_LT(src, vs.primaries());  // one reflection: the wall is rough
    const ViewSample& v = vs.samples[src];
    const ViewSample& e = vs.samples[vs.primaries() + k];
    EXPECT_EQ(continued[src], 1);
    EXPECT_EQ(pixel[k], src / 4);
    ASSERT_FALSE(e.background());
    EXPECT_NEAR(e.p.z, -1.0f, 1e-3f) << "chain end " << k << " is on the wall";
    // The end's mirror image in the floor lies on the camera ray through the primary (within the
    // lobe: GGX alpha 0.002, whose tails reach a few hundredths of a radian).
    const Vec3 image(e.p.x, -e.p.y, e.p.z);
    const float off = length(cross(normalize(image - cam), normalize(v.p - cam)));
    EXPECT_LT(off, 0.1f) << "chain end " << k;
    off_lobe += off > 0.01f;
    EXPECT_GT(dot(e.ng, e.wo), 0.0f);
    EXPECT_NEAR(dot(e.wo, normalize(v.p - e.p)), 1.0f, 1e-3f);
    // Throughput: the metal's Schlick Fresnel (f0 0.9) times G2 / G1 (~1 for a mirror).
    const float T = e.diffuse.x / 0.7f;
    EXPECT_GT(T, 0.88f) << "chain end " << k;
    EXPECT_LE(T, 1.0f) << "chain end " << k;
    EXPECT_NEAR(e.diffuse.y / 0.6f, T, 1e-4f);
    ++chained;
  }
  // Nearly every floor sub-sample reflects the wall (a few look past its top), nearly all within
  // 0.01 of the mirror direction.
  EXPECT_GT(chained, floor_samples * 9 / 10);
  EXPECT_LT(off_lobe, chained / 10);
  // Shading points: the chains' ends after the primaries, by pixel.
  const ShadingPoints sp = shading_points(vs, ShadingRate::Sample);
  const size_t pixels = 24 * 16;
  ASSERT_EQ(sp.chain_first.size(), pixels + 1);
  EXPECT_EQ(sp.chain_first[0], sp.first[pixels]);
  EXPECT_EQ(sp.chain_first[pixels], sp.size());
  for (size_t p = 0; p < pixels; ++p)
    for (uint32_t k = sp.chain_first[p]; k < sp.chain_first[p + 1]; ++k) {
      ASSERT_GE(sp.sample[k], vs.primaries());
      EXPECT_EQ(pixel[sp.sample[k] - vs.primaries()], p);
    }
  // Below the threshold only: a floor of roughness 0.3, or chains switched off, has none.
  EXPECT_EQ(make_view_samples(rt, 4, 0, 0).chains(), 0u);
  Scene rough = mirror_floor(dir, 0.3f);
  RayTracer rt_rough(rough);
  EXPECT_EQ(make_view_samples(rt_rough, 4, 0, kDefaultChainRoughness).chains(), 0u);
  // Round trip.
  save_view_samples(dir / "v.bin", vs);
  ViewSamples back = load_view_samples(dir / "v.bin");
  EXPECT_EQ(back.chain_source, vs.chain_source);
  EXPECT_EQ(back.dense_pixel, vs.dense_pixel);
  ASSERT_EQ(back.samples.size(), vs.samples.size());
  EXPECT_EQ(std::memcmp(back.samples.data(), vs.samples.data(), vs.samples.size() * sizeof(ViewSample)), 0);
}

// Dense samples: on a near-mirror sphere (its normals turn across a pixel far more than its lobe
// is wide) the pixels get 2S..64 more camera rays, which the sample rate shades in place of the
// S sub-samples (weights S / n); the pixel rate keeps the sub-samples; a rough sphere has none.
TEST(ViewSamples, NarrowLobesOnCurvedSurfacesGetDenseSamples) {
  test::TempDir dir;
  auto sphere = [&](float roughness) {
    return load_scene(dir.write("sphere.json", R"({ "camera": { "position": [0, 0, 3], "target": [0, 0, 0], "fov": 40 },
      "film": { "width": 16, "height": 16 },
      "materials": { "m": { "baseColor": [0.2, 0.3, 0.6], "roughness": )" + std::to_string(roughness) + R"(, "specular": 1 } },
      "geometry": [ { "shape": "sphere", "center": [0, 0, 0], "radius": 0.8, "segments": 64, "material": "m" } ] })"));
  };
  Scene s = sphere(0.05f);
  RayTracer rt(s);
  ViewSamples vs = make_view_samples(rt, 4, 0, 0);
  ASSERT_GT(vs.dense(), 0u);
  const size_t pixels = 16 * 16, d0 = vs.primaries() + vs.chains();
  std::vector<int> count(pixels, 0);
  for (size_t k = 0; k < vs.dense(); ++k) {
    ASSERT_LT(vs.dense_pixel[k], pixels);
    if (k) {
      ASSERT_GE(vs.dense_pixel[k], vs.dense_pixel[k - 1]);
    }
    ++count[vs.dense_pixel[k]];
    const ViewSample& d = vs.samples[d0 + k];
    if (!d.background()) {
      EXPECT_NEAR(length(d.p), 0.8f, 0.01f);
      EXPECT_LE(d.alpha, vs.samples[vs.dense_pixel[k] * 4].alpha + 1e-6f) << "a dense sample's lobe is filtered over less";
    }
  }
  size_t dense_pixels = 0;
  const ShadingPoints all = shading_points(vs, ShadingRate::Sample), px = shading_points(vs, ShadingRate::Pixel);
  for (size_t p = 0; p < pixels; ++p) {
    if (count[p] == 0) continue;
    ++dense_pixels;
    EXPECT_GE(count[p], 8);
    EXPECT_LE(count[p], kMaxDenseSamples);
    float w = 0;
    for (uint32_t k = all.first[p]; k < all.first[p + 1]; ++k) {
      EXPECT_GE(all.sample[k], d0) << "pixel " << p << " shades its dense samples";
      EXPECT_NEAR(all.weight[k], 4.0f / count[p], 1e-6f);
      w += all.weight[k];
    }
    EXPECT_LE(w, 4.0f + 1e-4f);
    for (uint32_t k = px.first[p]; k < px.first[p + 1]; ++k) EXPECT_LT(px.sample[k], vs.primaries());
  }
  EXPECT_GT(dense_pixels, 20u);
  // The budget: this sphere fills most of the film and would want 64 a pixel; in all they are at
  // most kDenseBudget times the primaries (each dense pixel keeping at least 2 S).
  EXPECT_LE(static_cast<double>(vs.dense()), kDenseBudget * static_cast<double>(vs.primaries()) + 8.0 * dense_pixels);
  Scene r = sphere(0.8f);
  RayTracer rt_r(r);
  EXPECT_EQ(make_view_samples(rt_r, 4, 0, 0).dense(), 0u);
}

}  // namespace
}  // namespace relight
