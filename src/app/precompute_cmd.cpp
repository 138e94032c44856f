// `relight precompute` and `relight merge`: a scene's transfer (F, M), whole or in row slices
// for a farm, and the slices joined.
#include "app/precompute_cmd.h"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <tuple>

#include "core/error.h"
#include "env/cpca.h"
#include "scene/raytracer.h"
#include "scene/scene.h"
#include "transfer/precompute.h"
#include "transfer/transfer.h"

namespace relight {

namespace fs = std::filesystem;

namespace {

// "A:B" -> [A, B).
std::pair<uint32_t, uint32_t> parse_rows(const std::string& text) {
  auto colon = text.find(':');
  try {
    if (colon == std::string::npos) throw std::invalid_argument("");
    size_t used = 0;
    unsigned long a = std::stoul(text.substr(0, colon), &used);
    if (used != colon) throw std::invalid_argument("");
    unsigned long b = std::stoul(text.substr(colon + 1), &used);
    if (used != text.size() - colon - 1 || a >= b || b > UINT32_MAX) throw std::invalid_argument("");
    return {static_cast<uint32_t>(a), static_cast<uint32_t>(b)};
  } catch (const std::exception&) {
    fail("", "--rows", "'" + text + "' is not a row range A:B with A < B");
  }
}

// "CxN" (clusters x vectors) of --env-cpca; empty: none.
std::optional<CpcaOptions> parse_cpca(const std::string& text) {
  if (text.empty()) return std::nullopt;
  CpcaOptions o;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &o.clusters, &x, &o.vectors, &extra) != 3 || (x != 'x' && x != 'X') ||
      o.clusters < 1 || o.clusters > kMaxCpcaClusters || o.vectors < 0 || o.vectors > 16 * 16 * 3)
    fail("", "--env-cpca", "'" + text + "' is not CLUSTERSxVECTORS (clusters 1-" + std::to_string(kMaxCpcaClusters) +
                               ", vectors 0-768), e.g. 64x8");
  return o;
}

// Replaces the environment part's coefficients with their CPCA compression (the transfer must
// hold every pixel's row) and says what it cost.
void compress_environment(Transfer& t, const CpcaOptions& o, const std::string& file) {
  if (!t.env.present()) fail(file, "--env-cpca", "the transfer has no environment part to compress");
  if (t.env.pixel_begin != 0 || t.env.pixel_end != uint32_t(t.view.width * t.view.height))
    fail(file, "--env-cpca", "a slice's environment part cannot be compressed: merge the slices with --env-cpca");
  const auto t0 = std::chrono::steady_clock::now();
  CpcaReport report;
  t.env_cpca = compress_cpca(t.env, o, &report);
  const size_t raw = t.env.bytes();
  t.env.coeffs.clear();
  t.env.coeffs.shrink_to_fit();
  std::fprintf(stderr,
               "environment CPCA: %zu clusters x %d vectors, %.1f MiB (uncompressed %.1f MiB), relative squared error "
               "%.3g, %d passes, %.2f s\n",
               t.env_cpca.clusters(), t.env_cpca.vectors, t.env_cpca.bytes() / 1048576.0, raw / 1048576.0, report.error,
               report.passes, seconds_since(t0));
}

int cmd_precompute(const std::string& scene_path, const std::string& out, PrecomputeSettings s, EnvSettings env,
                   const std::string& cpca, const std::string& rows, int width, int height, bool reuse, bool quiet) {
  const std::optional<CpcaOptions> cpca_options = parse_cpca(cpca);
  if (cpca_options && !rows.empty())
    fail("", "--env-cpca", "is for the whole transfer; a slice's is compressed when merging (merge --env-cpca)");
  if (fs::path(out).extension() != ".xfer") fail(out, "", "output must be a .xfer file");
  Scene scene = load_scene(scene_path, {width, height, 0});
  // The environment's part: by default where the scene has an environment (order 4: 16
  // coefficients a channel), --env-order N forces it (any map can be swapped in at render time).
  if (env.order < 0) env.order = scene.environment ? 4 : 0;
  if (env.order == 0) warn_if_environment(scene, nullptr);
  uint32_t a = 0, b = UINT32_MAX;
  if (!rows.empty()) std::tie(a, b) = parse_rows(rows);
  if (reuse && fs::exists(out)) {
    // Reuse only an intact transfer for this very scene, film and settings, holding the rows
    // asked for: the whole transfer, or with --rows that slice (a farm's rerun skips its
    // finished slices).
    try {
      Transfer old = load_transfer(out);
      check_transfer_scene(old, scene, out);
      const bool same_rows = rows.empty() ? old.complete()
                                          : old.row_begin == a && old.row_end == std::min(b, old.total_rows);
      const std::string what = rows.empty() ? "" : " and rows " + rows;
      // (With an environment part: only a file that holds environment rows made with the same
      // settings; a slice of F or M rows alone is recomputed, since its file does not say
      // whether its transfer has an environment part.)
      const bool same_env = env.order == 0 ? !old.env.present()
                                           : old.env.order == env.order && old.env.paths == env.paths &&
                                                 old.env.bounces == (env.bounces >= 0 ? env.bounces : s.bounces);
      if (std::memcmp(&old.settings, &s, sizeof s) == 0 && same_rows && same_env) {
        std::fprintf(stderr, "precompute: %s is up to date for %s (same scene, film, settings%s): reused\n",
                     out.c_str(), scene_path.c_str(), what.c_str());
        return 0;
      }
      std::fprintf(stderr, "note: %s was made with other settings or rows; recomputing\n", out.c_str());
    } catch (const Error& e) {
      std::fprintf(stderr, "note: existing %s is not usable (%s); recomputing\n", out.c_str(), e.what());
    }
  }
  RayTracer rt(scene);
  PrecomputeStats st;
  auto t0 = std::chrono::steady_clock::now();
  Transfer t = precompute(rt, s, a, b, !quiet, &st, env);
  if (cpca_options) compress_environment(t, *cpca_options, out);
  save_transfer(out, t);
  double total = seconds_since(t0);
  if (t.env.present())
    std::fprintf(stderr, "precompute: environment SH order %d, %zu pixels %.2f s (%.2f Mrays/s)\n", t.env.order,
                 t.env.rows(), st.seconds_env, st.rays_env / std::max(1e-9, st.seconds_env) * 1e-6);
  std::fprintf(stderr,
               "precompute: %dx%d, samples %.2f s, F %zu rows %.2f s (%.2f Mrays/s), M %zu rows %.2f s "
               "(%.2f Mrays/s), total %.2f s, %.1f MiB\n",
               scene.film.width, scene.film.height, st.seconds_samples, t.F.rows(), st.seconds_f,
               st.rays_f / std::max(1e-9, st.seconds_f) * 1e-6, t.M.rows(), st.seconds_m,
               st.rays_m / std::max(1e-9, st.seconds_m) * 1e-6, total,
               static_cast<double>(fs::file_size(out)) / (1 << 20));
  return 0;
}

int cmd_merge(const std::string& out, const std::vector<std::string>& parts, const std::string& cpca) {
  const std::optional<CpcaOptions> cpca_options = parse_cpca(cpca);
  for (const auto& p : parts)
    if (same_file(out, p)) fail(out, "-o", "is one of the slices: the merged file would replace it");
  std::vector<Transfer> ts;
  for (const auto& p : parts) ts.push_back(load_transfer(p));
  Transfer t = merge_transfers(std::move(ts), parts);
  if (cpca_options) compress_environment(t, *cpca_options, out);
  save_transfer(out, t);
  std::fprintf(stderr, "merged %zu slices into %s (%u rows)\n", parts.size(), out.c_str(), t.total_rows);
  return 0;
}

struct PrecomputeArgs {
  std::string scene, out, rows;
  PrecomputeSettings settings;
  EnvSettings env{-1, 256, -1};  // order -1: 4 where the scene has an environment, else 0
  std::string cpca;
  int width = 0, height = 0;
  bool reuse = false;
};

struct MergeArgs {
  std::string out, cpca;
  std::vector<std::string> parts;
};

}  // namespace

Command add_precompute_command(CLI::App& app, const GlobalOptions& global) {
  auto* pre = app.add_subcommand("precompute", "Precompute the transfer (F, M) of a scene into a .xfer file");
  auto a = std::make_shared<PrecomputeArgs>();
  PrecomputeSettings& ps = a->settings;
  pre->add_option("scene", a->scene, "Scene file")->required();
  pre->add_option("-o,--output", a->out, "Output transfer file (.xfer)")->required();
  pre->add_option("--view-spp", ps.view_spp, "View sub-samples per pixel")->check(CLI::Range(1, 64))->capture_default_str();
  pre->add_option("--gather", ps.gather_count, "Gather samples (at most 65536)")->check(CLI::Range(2, kMaxGatherSamples))->capture_default_str();
  pre->add_option("--paths", ps.paths, "Final-gather paths per pixel")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  pre->add_option("--gather-paths", ps.gather_paths, "Paths per gather sample for M")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  pre->add_option("--bounces", ps.bounces, "Bounces carried by M (0: one-bounce indirect)")->check(CLI::Range(0, 1024))->capture_default_str();
  pre->add_option("--coeffs", ps.coeffs, "Wavelet coefficients kept per F row (0: all)")->check(CLI::Range(0, 1 << 24))->capture_default_str();
  pre->add_option("--coeffs-m", ps.coeffs_m, "Wavelet coefficients kept per M row (0: all)")->check(CLI::Range(0, 1 << 24))->capture_default_str();
  pre->add_flag_callback("--no-fold", [&ps] { ps.fold = 0; },
                         "Drop what truncation cuts instead of folding its expected share into each row's root coefficient (the bias comparison)");
  pre->add_option("--chain-roughness", ps.chain_roughness,
                  "Specular chains: view sub-samples on surfaces of roughness below this follow their specular lobe to the "
                  "surface it reflects, shaded every frame (sharp reflections that move with the lights; 0: none)")
      ->check(finite_in(0.0, 1.0))
      ->capture_default_str();
  pre->add_option("--kernel", ps.kernel_radius, "Interpolation kernel radius in gather spacings")->check(finite_in(0.5, 16.0))->capture_default_str();
  pre->add_option("--prior-lights", ps.prior_lights, "Random lights that measure each coefficient's importance (0: use --importance)")->check(CLI::Range(0, 4096))->capture_default_str();
  pre->add_option("--importance", ps.importance, "With --prior-lights 0: importance |c| * support^E")->check(finite_in(0.0, 2.0))->capture_default_str();
  pre->add_option("--seed", ps.seed, "Random seed")->capture_default_str();
  pre->add_option("--env-order", a->env.order,
                  "Environment PRT: SH order of each pixel's transfer vector (bands 0..N-1; 0: none; default 4 where the "
                  "scene has an environment, else 0)")
      ->check(CLI::Range(0, 16));
  pre->add_option("--env-paths", a->env.paths, "Environment PRT: paths per pixel")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  pre->add_option("--env-bounces", a->env.bounces,
                  "Environment PRT: reflections a path may make after the first before it escapes (default: --bounces)")
      ->check(CLI::Range(0, 1024));
  pre->add_option("--env-cpca", a->cpca,
                  "Environment PRT: store its transfer CPCA-compressed (Sloan et al. 2003), CLUSTERSxVECTORS, e.g. 64x8");
  pre->add_option("--rows", a->rows, "Compute only rows A:B (a slice for a farm; join with merge)");
  pre->add_flag("--reuse", a->reuse, "Keep the output if it is already a valid transfer for this scene, film and settings");
  add_film_size(pre, a->width, a->height, "the scene's film");
  return {pre, [a, &global] {
    return cmd_precompute(a->scene, a->out, a->settings, a->env, a->cpca, a->rows, a->width, a->height, a->reuse,
                          global.quiet);
  }};
}

Command add_merge_command(CLI::App& app, const GlobalOptions&) {
  auto* mrg = app.add_subcommand("merge", "Join precompute slices into one transfer file");
  auto a = std::make_shared<MergeArgs>();
  mrg->add_option("-o,--output", a->out, "Output transfer file")->required();
  mrg->add_option("parts", a->parts, "Slice files")->required();
  mrg->add_option("--env-cpca", a->cpca, "Store the merged environment part CPCA-compressed, CLUSTERSxVECTORS (e.g. 64x8)");
  return {mrg, [a] { return cmd_merge(a->out, a->parts, a->cpca); }};
}

}  // namespace relight
