#pragma once
// The transfer: T = F (I + M), both factors stored as wavelet-compressed rows, and the
// versioned transfer file (.xfer) that holds them with the samples they refer to.
//
//   L_ind(x) = multiplier(x) * sum_g F[x, g] D'_g,   D' = D + M D,   D_g = rho_g / pi E_g
//
// F rows: one per (pixel, group of its sub-samples that share a receiver). A diffuse group has
// one scalar channel with its albedo factored out into `multiplier` (so F applied to D = 1 is 1
// in a closed scene); a glossy group has three channels (R, G, B) holding f cos / p with the
// fixed view direction folded in, and multiplier = the group's share of the pixel.
// M rows: one per gather sample, three channels, all bounces after the first (M = G + G^2 + ...).
// Each row keeps its K most important Haar coefficients, most important first (so a prefix is
// the best shorter row), packed in 32-bit words:
//   1 channel:  word = index << 16 | half(value)                          (4 bytes a coefficient)
//   3 channels: words = index << 16 | half(R),  half(G) << 16 | half(B)    (8 bytes)
// so gather sample counts are limited to 65536 (kMaxGatherSamples). The decode of these words,
// for both devices: transfer/rows_common.h.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "gather/gather_samples.h"
#include "gather/view_samples.h"
#include "scene/scene.h"
#include "transfer/rows_common.h"

namespace relight {

struct PrecomputeSettings {
  int view_spp = 4;           // view sub-samples per pixel (S)
  int gather_count = 8192;    // gather samples (N), at most kMaxGatherSamples
  int paths = 1024;           // final-gather paths per pixel (split over its sub-samples)
  int gather_paths = 256;     // paths per gather sample for M
  int bounces = 16;           // bounces in M (0: single-bounce indirect only)
  int coeffs = 512;           // K for F rows (0: keep all); 512 meets the accuracy targets (bench)
  int coeffs_m = 256;         // K for M rows (0: keep all)
  float kernel_radius = 2.0f; // interpolation kernel radius, in gather spacings
  // Coefficient importance |c_j| * sigma_j, with sigma_j the RMS of coefficient j of the direct
  // lighting D over `prior_lights` random point lights placed in front of the scene's surfaces
  // (the expected magnitude of the lighting on the wavelet's support, measured). With
  // prior_lights = 0: sigma_j = support_j^importance.
  int prior_lights = 32;
  float importance = 0.5f;
  uint32_t seed = 0;
  // 1: what truncation drops is folded into each row's root coefficient as the prior expects it
  // (Transfer::prior_mean; needs prior_lights > 0); 0: dropped (precompute --no-fold).
  int32_t fold = 1;
  // Sub-samples on surfaces of roughness below this follow their specular lobe to the surface
  // it reflects (gather/view_samples.h, specular chains); 0: none.
  float chain_roughness = kDefaultChainRoughness;
};
static_assert(sizeof(PrecomputeSettings) == 52);

struct RowInfo {
  uint32_t target = 0;    // F: pixel index (y * width + x); M: gather sample index
  uint32_t channels = 1;  // 1 or 3
  Vec3 multiplier{1, 1, 1};
  float kept = 1;         // fraction of the row's energy (sum of squared coefficients) kept
  float norm = 0;         // L2 norm of the full row (all channels)
};
static_assert(sizeof(RowInfo) == 28);

inline constexpr int kMaxGatherSamples = 65536;

// Rows laid end to end: row r's words are [wbegin[r], wbegin[r+1]), holding
// (wbegin[r+1] - wbegin[r]) / channels coefficients.
struct RowSet {
  std::vector<RowInfo> info;
  std::vector<uint64_t> wbegin{0};
  std::vector<uint32_t> words;
  size_t rows() const { return info.size(); }
  size_t coefficients(size_t r) const {
    return (wbegin[r + 1] - wbegin[r]) / (info[r].channels == 1 ? 1 : 2);
  }
  size_t coefficients() const;
  size_t bytes() const { return info.size() * sizeof(RowInfo) + words.size() * sizeof(uint32_t); }
  void append(const RowInfo& ri, const std::vector<uint32_t>& row_words);
  void append(const RowSet& other, size_t row);
  // The same rows cut to at most K coefficients each (their K most important). With `fold` (a
  // transfer's prior_mean), what the cut coefficients contribute on average is added to each
  // row's first coefficient where that is the root's, as the precompute folds the coefficients
  // it drops (docs/DESIGN.md "Truncation without bias").
  RowSet truncated(size_t K, const std::vector<float>& fold = {}) const;
  // Per target t < `targets`, its rows are [first[t], first[t + 1]) (rows in target order; an
  // F's targets are pixels). Throws Error naming `what` for a row whose target is not below
  // `targets`.
  std::vector<uint32_t> target_first(size_t targets, const std::string& what) const;
};

// Packing of one coefficient (see above).
inline uint32_t pack_scalar(uint32_t index, uint16_t h) { return index << 16 | h; }

// The environment's transfer (environment PRT for the fixed view; docs/DESIGN.md, "Environment
// lighting"): per pixel, the spherical-harmonic coefficients (sh/sh.h's convention, order n:
// n² a channel) of the pixel's transfer function T_x(ω) — visibility, interreflections and the
// BRDF towards the camera folded in, the mean over the pixel's view samples (a background
// sub-sample sees the environment itself: its basis values at the camera ray's direction) —
// so that the pixel's radiance under an environment of coefficients l (R, G, B) is
//   L_env(x, c) = sum_k T[x][k][c] l[k][c].
// Rows are pixels (y * width + x); a slice holds pixels [pixel_begin, pixel_end), which are
// rows F + M + pixel of the transfer's row order (F, then M, then these).
struct EnvTransfer {
  int32_t order = 0;    // SH order n (bands 0 … n−1); 0: the transfer has no environment part
  int32_t paths = 0;    // paths per pixel (split over its view samples)
  int32_t bounces = 0;  // reflections after the first that a path may make before it escapes
  uint32_t pixel_begin = 0, pixel_end = 0;
  std::vector<float> coeffs;  // rows() x order² x 3 (R, G, B innermost)
  bool present() const { return order > 0; }
  size_t rows() const { return pixel_end - pixel_begin; }
  size_t stride() const { return size_t(order) * order * 3; }  // floats a pixel
  size_t bytes() const { return coeffs.size() * sizeof(float); }
};

// The environment's transfer compressed by CPCA (Sloan et al. 2003; env/cpca.h makes and uses
// it): `precompute --env-cpca CxN` stores it instead of EnvTransfer's coefficients.
inline constexpr int kMaxCpcaClusters = 65535;
inline constexpr uint16_t kNoCluster = 0xffff;

struct CpcaTransfer {
  int32_t order = 0;  // SH order of the transfer it was made from (0: nothing)
  int32_t vectors = 0;  // N
  int32_t paths = 0, bounces = 0;  // carried from the EnvTransfer
  uint32_t pixel_begin = 0, pixel_end = 0;  // the pixels it covers, as EnvTransfer's
  // Per cluster, its mean then its N orthonormal vectors, each stride() floats in EnvTransfer's
  // row layout (SH index major, R, G, B innermost): clusters() × (N + 1) × stride().
  std::vector<float> basis;
  std::vector<uint16_t> cluster;  // per pixel (rows()): its cluster or kNoCluster
  std::vector<float> weights;     // per pixel, N weights (0 for kNoCluster)
  bool present() const { return order > 0; }
  size_t rows() const { return pixel_end - pixel_begin; }
  size_t stride() const { return size_t(order) * order * 3; }
  size_t clusters() const { return stride() ? basis.size() / ((size_t(vectors) + 1) * stride()) : 0; }
  size_t bytes() const {
    return basis.size() * sizeof(float) + cluster.size() * sizeof(uint16_t) + weights.size() * sizeof(float);
  }
};

// How the compression went: the total squared reconstruction error sum_x |T_x − T'_x|² after
// each pass's assignment (k-means passes first, then CPCA), relative to sum_x |T_x|². It never
// increases: each assignment and each refit can only lower it.
// What `precompute` makes of the environment (order 0: nothing; the defaults of
// `relight precompute --env-order`).
struct EnvSettings {
  int order = 0;     // 1 … 16 (bands 0 … order−1)
  int paths = 256;   // per pixel
  int bounces = -1;  // -1: the transfer's (PrecomputeSettings::bounces)
};

struct CoarseGrid;
struct TruncationProbes;

struct Transfer {
  uint64_t scene_hash = 0;  // scene_hash() of the scene it was made for
  PrecomputeSettings settings;
  ViewSamples view;
  GatherSamples gather;
  // The pixel groups of F (one per F row, in row order) are derived from the view samples;
  // F and M rows; for a slice, only rows [row_begin, row_end) of F-then-M are present.
  RowSet F, M;
  // The lighting prior's mean Haar coefficient of the direct light, each over the root's (N
  // values, prior_mean[0] = 1; empty: no fold): a dropped coefficient c_j of a row is expected to
  // contribute c_j prior_mean[j] times the root's coefficient of D, so truncation adds
  // sum over dropped of c_j prior_mean[j] to the row's root coefficient (always kept, first).
  // Stored in the gather section.
  std::vector<float> prior_mean;
  EnvTransfer env;          // optional (env.present()); its coeffs empty when env_cpca holds them
  CpcaTransfer env_cpca;    // optional: the environment part CPCA-compressed
  // A quality level's F on a coarser pixel grid (transfer/coarse_grid.h; made in memory, never
  // saved): F's rows are the cells' corners, each pixel's indirect light is upsampled from them.
  // Null: every pixel has its own rows.
  std::shared_ptr<const CoarseGrid> f_grid;
  // F cut at render time below what is stored (transfer/probes.h; in memory, never saved): the
  // probe pixels' longer rows, whose ratio to the cut ones divides out each frame's truncation
  // bias. Null: no correction (and always with f_grid: the probes' pixels are not its rows).
  std::shared_ptr<const TruncationProbes> f_probes;
  uint32_t total_rows = 0;  // F rows + M rows (+ pixels with an environment part) of the complete transfer
  uint32_t row_begin = 0, row_end = 0;
  bool complete() const { return row_begin == 0 && row_end == total_rows; }
};

// Hash of everything a transfer depends on except the lights and the sampling settings
// (which the file stores beside it): geometry, materials, textures, camera, film size.
uint64_t scene_hash(const Scene& scene);

// Transfer file: magic "RLXFER", format version, then sections (header, view samples, gather
// samples, F, M), each with its own size and checksum; written to a temporary and renamed.
inline constexpr uint32_t kTransferVersion = 3;  // 2: gather samples keep their BRDF (stand-ins); 3: specular chains
void save_transfer(const std::filesystem::path& path, const Transfer& t);
Transfer load_transfer(const std::filesystem::path& path);
// The film size (width, height) a transfer file was made at, from its section headers and the
// view section's first words alone (nothing else read or checksummed: load_transfer does that).
// Throws, as load_transfer does, for a file that is not a transfer of this version.
std::pair<int, int> transfer_film_size(const std::filesystem::path& path);
// Fails unless `t` was made for `scene` (same film size, same hash) and is complete.
void check_transfer_for(const Transfer& t, const Scene& scene, const std::string& file);
// The same without the completeness check (a slice for this scene passes).
void check_transfer_scene(const Transfer& t, const Scene& scene, const std::string& file);

// Joins slices into the complete transfer; fails unless they agree and cover every row once.
Transfer merge_transfers(std::vector<Transfer> parts, const std::vector<std::string>& names);

// Multi-line human summary (relight info).
std::string describe_transfer(const Transfer& t);

}  // namespace relight
