#include "gpu/transfer_gpu.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "common.h"
#include "transfer/coarse_grid.h"
#include "transfer/f_tiles.h"
#include "transfer/probes.h"
#include "transfer/haar.h"
#include "transfer/rows_common.h"
#include "haar_forward.spv.h"
#include "rows.spv.h"
#include "rows_texel.spv.h"
#include "rows_tiles.spv.h"
#include "probes.spv.h"

namespace relight::gpu {

static_assert(sizeof(HaarNode) == 32);
static_assert(sizeof(HaarPush) == 16);
static_assert(sizeof(RowHeader) == 32);
static_assert(sizeof(RowsPush) == 16);
static_assert(sizeof(TilesPush) == 16);
static_assert(RELIGHT_F_TILE == 8, "rows_tiles.comp unpacks eight halves an entry");

namespace {
uint32_t groups(size_t n) { return static_cast<uint32_t>((n + RELIGHT_WG - 1) / RELIGHT_WG); }

struct RowUpload {
  std::vector<RowHeader> headers;
  std::vector<uint32_t> target_rows;
  uint64_t words = 0;  // words uploaded (with pad4: the padded rows)
};

// Row headers and target ranges. With pad4 (the texel variant of rows.comp reads four words a
// fetch), every row starts at a multiple of four words and is padded to one with zero
// coefficients (index 0, value +0, which add nothing: the coefficients of D' are finite);
// write_words() lays the words out that way.
RowUpload row_headers(const RowSet& rows, size_t targets, bool pad4) {
  RowUpload u;
  u.headers.resize(rows.rows());
  u.target_rows.assign(targets + 1, 0);
  for (size_t r = 0; r < rows.rows(); ++r) {
    const RowInfo& ri = rows.info[r];
    uint64_t begin = rows.wbegin[r], end = rows.wbegin[r + 1];
    if (pad4) {
      begin = u.words;
      end = begin + (rows.wbegin[r + 1] - rows.wbegin[r] + 3) / 4 * 4;
    }
    u.words = end;
    if (end > UINT32_MAX) throw Error("GPU: transfer too large for 32-bit word offsets");
    u.headers[r] = {static_cast<uint32_t>(begin), static_cast<uint32_t>(end), ri.channels, ri.target,
                    ri.multiplier.x, ri.multiplier.y, ri.multiplier.z, 0};
    if (r > 0 && ri.target < rows.info[r - 1].target) throw Error("GPU: rows are not in target order");
    u.target_rows[ri.target + 1]++;
  }
  for (size_t t = 0; t < targets; ++t) u.target_rows[t + 1] += u.target_rows[t];
  return u;
}

// The rows' words at the offsets of `u`'s headers, zeros between.
void write_words(const RowSet& rows, const RowUpload& u, uint32_t* dst) {
  std::memset(dst, 0, u.words * 4);
  for (size_t r = 0; r < rows.rows(); ++r)
    std::memcpy(dst + u.headers[r].word_begin, rows.words.data() + rows.wbegin[r],
                (rows.wbegin[r + 1] - rows.wbegin[r]) * 4);
}
}  // namespace

struct GpuTransfer::Impl {
  const Context& ctx;
  size_t N, pixels;
  uint32_t width;
  uint32_t grid;  // F's rows are every `grid`-th pixel's (a coarse-grid level), else 1
  FValues f_values = FValues::Half;  // the F tiles' values (the rows path: always the rows' halves)
  bool texels = false;  // rows reads through texel buffers (initialized by make_rows)
  std::vector<std::pair<uint32_t, uint32_t>> levels;  // (first, count) leaves first, then deepest up
  ComputePipeline haar, rows;
  std::unique_ptr<Buffer> nodes, level_list, d, scratch, coef_d, dp, coef_dp, out;
  std::unique_ptr<Buffer> m_headers, m_words, m_targets, f_headers, f_words, f_targets;
  VkDescriptorSet haar_d = VK_NULL_HANDLE, haar_dp = VK_NULL_HANDLE, m_set = VK_NULL_HANDLE,
                  f_set = VK_NULL_HANDLE;
  uint32_t m_rows = 0;
  // F through pixel tiles (rows_tiles.comp): per kind (scalar, RGB) its headers, indices,
  // values and slot multipliers.
  std::unique_ptr<ComputePipeline> tiles;
  std::unique_ptr<Buffer> tile_headers[2], tile_indices[2], tile_values[2], tile_mult[2];
  VkDescriptorSet tile_set[2] = {VK_NULL_HANDLE, VK_NULL_HANDLE};
  uint32_t tile_count[2] = {0, 0};
  uint64_t tile_entries = 0;
  size_t tile_bytes = 0;
  // Truncation probes (transfer/probes.h), where F was cut at render time: their long rows
  // (through rows.comp), their values, pixels, cells and the cells' ratios, and probes.comp.
  std::unique_ptr<ComputePipeline> probes;
  std::unique_ptr<Buffer> p_headers, p_words, p_targets, p_values, p_zeros, p_pixels, p_cells, p_chunks, p_ratios;
  VkDescriptorSet p_rows_set = VK_NULL_HANDLE, p_set = VK_NULL_HANDLE;
  uint32_t probe_chunks = 0;

  Impl(const Context& c, const Transfer& t)
      : ctx(c),
        N(t.gather.samples.size()),
        pixels(static_cast<size_t>(t.view.width) * t.view.height),
        width(static_cast<uint32_t>(t.view.width)),
        grid(t.f_grid ? static_cast<uint32_t>(t.f_grid->grid) : 1u),
        haar(c, kHaarForwardSpv, sizeof(kHaarForwardSpv) / 4, 5, sizeof(HaarPush), "haar_forward"),
        rows(make_rows(c, t, texels)) {}

  // rows.comp or, where the context reads through texel buffers and every array fits, its
  // texel variant (the same arithmetic, one invocation per target; headers as two RGBA32UI
  // texels, words four to an RGBA32UI texel, rows padded to multiples of four words).
  static ComputePipeline make_rows(const Context& c, const Transfer& t, bool& texel) {
    const size_t limit = c.max_texel_elements();
    auto fits = [&](const RowSet& r) { return (r.words.size() + 3 * r.rows()) / 4 <= limit && 2 * r.rows() <= limit; };
    texel = c.texel_loads() && fits(t.F) && fits(t.M) && t.gather.samples.size() <= limit &&
            static_cast<size_t>(t.view.width) * t.view.height < limit;
    if (!texel) return ComputePipeline(c, kRowsSpv, sizeof(kRowsSpv) / 4, 6, sizeof(RowsPush), "rows");
    const VkFormat u4 = VK_FORMAT_R32G32B32A32_UINT, f4 = VK_FORMAT_R32G32B32A32_SFLOAT, u1 = VK_FORMAT_R32_UINT,
                   none = VK_FORMAT_UNDEFINED;
    return ComputePipeline(c, kRowsTexelSpv, sizeof(kRowsTexelSpv) / 4, 6, sizeof(RowsPush), "rows (texels)", 0,
                           {u4, u4, f4, none, none, u1});
  }
};

GpuTransfer::GpuTransfer(const Context& ctx, const Transfer& t, bool f_tiles, FValues f_values)
    : impl_(std::make_unique<Impl>(ctx, t)) {
  Impl& m = *impl_;
  // Haar tree: the CPU basis's own node records (one numbering, one set of weights), and the
  // node ids of each level, leaves first then bottom-up.
  const HaarBasis basis(t.gather.nodes);
  const auto& gn = t.gather.nodes;
  std::vector<HaarNode> nodes(gn.size());
  std::vector<int> depth(gn.size(), 0);
  int max_depth = 0;
  for (size_t i = 0; i < gn.size(); ++i) {
    const HaarBasis::Node& b = basis.nodes()[i];
    nodes[i] = {b.left, b.right, b.leaf, b.coef, b.a, b.b, 0, 0};
    if (b.left >= 0) {
      depth[b.left] = depth[b.right] = depth[i] + 1;
      max_depth = std::max(max_depth, depth[i] + 1);
    }
  }
  std::vector<uint32_t> list;
  auto add_level = [&](auto pred) {
    uint32_t first = static_cast<uint32_t>(list.size());
    for (size_t i = 0; i < gn.size(); ++i)
      if (pred(i)) list.push_back(static_cast<uint32_t>(i));
    m.levels.emplace_back(first, static_cast<uint32_t>(list.size()) - first);
  };
  add_level([&](size_t i) { return gn[i].leaf(); });
  for (int d = max_depth; d >= 0; --d)
    add_level([&](size_t i) { return !gn[i].leaf() && depth[i] == d; });

  auto upload = [&](const void* data, size_t bytes) {
    auto b = std::make_unique<Buffer>(ctx, bytes, false);
    b->upload(data, bytes);
    uploaded_ += bytes;
    return b;
  };
  m.nodes = upload(nodes.data(), nodes.size() * sizeof(HaarNode));
  m.level_list = upload(list.data(), list.size() * 4);
  const size_t v4 = 16;
  m.d = std::make_unique<Buffer>(ctx, m.N * v4, true);
  m.scratch = std::make_unique<Buffer>(ctx, gn.size() * v4, false);
  m.coef_d = std::make_unique<Buffer>(ctx, m.N * v4, false);
  m.dp = std::make_unique<Buffer>(ctx, m.N * v4, false);
  m.coef_dp = std::make_unique<Buffer>(ctx, m.N * v4, false);
  m.out = std::make_unique<Buffer>(ctx, m.pixels * v4, true);

  RowUpload mu = row_headers(t.M, m.N, m.texels);
  m.m_rows = static_cast<uint32_t>(t.M.rows());
  m.m_headers = upload(mu.headers.data(), mu.headers.size() * sizeof(RowHeader));
  auto upload_words = [&](const RowSet& rows, const RowUpload& u) {
    auto b = std::make_unique<Buffer>(ctx, u.words * 4, false);
    b->upload_fill(u.words * 4, [&](void* p) { write_words(rows, u, static_cast<uint32_t*>(p)); });
    uploaded_ += u.words * 4;
    return b;
  };
  m.m_words = upload_words(t.M, mu);
  m.m_targets = upload(mu.target_rows.data(), mu.target_rows.size() * 4);
  FTiles ft;
  if (m.texels && f_tiles) {
    ft = make_f_tiles(t.F, t.view.width, t.view.height, ctx.max_texel_elements(), m.grid, f_values == FValues::Snorm8);
    // No tiles: they would not fit (F stays rows), unless F has no rows (the output stays 0).
    f_tiles = ft.kind[0].tiles() + ft.kind[1].tiles() > 0 || t.F.rows() == 0;
  }
  if (m.texels && f_tiles) {
    const VkFormat u4 = VK_FORMAT_R32G32B32A32_UINT, f4 = VK_FORMAT_R32G32B32A32_SFLOAT;
    static_assert(TILE_BIND_OUTPUT == 5);
    const VkFormat values = f_values == FValues::Snorm8 ? VK_FORMAT_R32G32_UINT : u4;
    m.tiles = std::make_unique<ComputePipeline>(ctx, kRowsTilesSpv, sizeof(kRowsTilesSpv) / 4, 6, sizeof(TilesPush),
                                                "rows (tiles)", 0,
                                                std::vector<VkFormat>{u4, u4, values, f4, f4, VK_FORMAT_UNDEFINED});
    m.f_values = f_values;
    // Each array as a buffer of at least one zero texel (a kind without tiles still binds one).
    static const uint32_t zeros[4] = {0, 0, 0, 0};
    auto upload_array = [&](const auto& v) { return v.empty() ? upload(zeros, sizeof zeros) : upload(v.data(), v.size() * 4); };
    for (int k = 0; k < 2; ++k) {
      m.tile_count[k] = static_cast<uint32_t>(ft.kind[k].tiles());
      m.tile_headers[k] = upload_array(ft.kind[k].headers);
      m.tile_indices[k] = upload_array(ft.kind[k].indices);
      m.tile_values[k] = upload_array(ft.kind[k].values);
      m.tile_mult[k] = upload_array(ft.kind[k].mult);
      m.tile_set[k] = m.tiles->bind({m.tile_headers[k].get(), m.tile_indices[k].get(), m.tile_values[k].get(),
                                     m.tile_mult[k].get(), m.coef_dp.get(), m.out.get()});
    }
    m.tile_bytes = ft.bytes();
    m.tile_entries = ft.kind[0].entries + ft.kind[1].entries;
    // Pixels in no tile (background only) keep indirect light 0.
    std::vector<float> zero_image(m.pixels * 4, 0.0f);
    m.out->upload(zero_image.data(), zero_image.size() * 4);
  } else {
    RowUpload fu = row_headers(t.F, m.pixels, m.texels);
    m.f_headers = upload(fu.headers.data(), fu.headers.size() * sizeof(RowHeader));
    m.f_words = upload_words(t.F, fu);
    m.f_targets = upload(fu.target_rows.data(), fu.target_rows.size() * 4);
  }

  if (t.f_probes) {
    static_assert(kProbeCells == RELIGHT_PROBE_CELLS);
    static_assert(kProbeRatioMin == float(RELIGHT_PROBE_RATIO_MIN) && kProbeRatioMax == float(RELIGHT_PROBE_RATIO_MAX));
    const TruncationProbes& p = *t.f_probes;
    m.probe_chunks = static_cast<uint32_t>(p.rows.rows());  // (one target a chunk)
    RowUpload pu = row_headers(p.rows, p.rows.rows(), m.texels);
    m.p_headers = upload(pu.headers.data(), pu.headers.size() * sizeof(RowHeader));
    m.p_words = upload_words(p.rows, pu);
    m.p_targets = upload(pu.target_rows.data(), pu.target_rows.size() * 4);
    m.p_values = std::make_unique<Buffer>(ctx, p.rows.rows() * v4, false);
    const std::vector<float> zeros(p.rows.rows() * 4, 0.0f);  // (rows.comp's addend: the chunks' sums as they are)
    m.p_zeros = upload(zeros.data(), zeros.size() * 4);
    m.p_pixels = upload(p.pixel.data(), p.pixel.size() * 4);
    m.p_cells = upload(p.cell_first.data(), p.cell_first.size() * 4);
    m.p_chunks = upload(p.chunk_first.data(), p.chunk_first.size() * 4);
    m.p_ratios = std::make_unique<Buffer>(ctx, kProbeCells * kProbeCells * v4, true);
    m.probes = std::make_unique<ComputePipeline>(ctx, kProbesSpv, sizeof(kProbesSpv) / 4, 6, 0, "probes");
    m.p_rows_set = m.rows.bind({m.p_headers.get(), m.p_words.get(), m.coef_dp.get(), m.p_values.get(),
                                m.p_zeros.get(), m.p_targets.get()});
    m.p_set = m.probes->bind(
        {m.p_values.get(), m.p_pixels.get(), m.p_cells.get(), m.p_ratios.get(), m.out.get(), m.p_chunks.get()});
  }
  m.haar_d = m.haar.bind({m.nodes.get(), m.level_list.get(), m.d.get(), m.scratch.get(), m.coef_d.get()});
  m.haar_dp = m.haar.bind({m.nodes.get(), m.level_list.get(), m.dp.get(), m.scratch.get(), m.coef_dp.get()});
  m.m_set = m.rows.bind({m.m_headers.get(), m.m_words.get(), m.coef_d.get(), m.dp.get(), m.d.get(), m.m_targets.get()});
  if (!m.tiles)
    m.f_set = m.rows.bind({m.f_headers.get(), m.f_words.get(), m.coef_dp.get(), m.out.get(), m.d.get(), m.f_targets.get()});
}

GpuTransfer::~GpuTransfer() = default;

FValues GpuTransfer::f_values() const { return impl_->tiles ? impl_->f_values : FValues::Half; }

FValues parse_f_values(const std::string& name, const std::string& option) {
  if (name == "half") return FValues::Half;
  if (name == "snorm8") return FValues::Snorm8;
  throw Error(option + ": '" + name + "' is not one of half, snorm8");
}

size_t GpuTransfer::f_stream_bytes() const {
  const Impl& m = *impl_;
  if (m.tiles) return m.tile_bytes + m.pixels * 16;
  return m.f_headers->size() + m.f_words->size() + m.f_targets->size() + m.pixels * 16;
}
size_t GpuTransfer::m_stream_bytes() const {
  const Impl& m = *impl_;
  return m.m_headers->size() + m.m_words->size() + m.m_targets->size() + m.N * 32;
}

bool GpuTransfer::texel_loads() const { return impl_->texels; }
bool GpuTransfer::f_tiles() const { return impl_->tiles != nullptr; }
std::pair<uint32_t, uint32_t> GpuTransfer::f_tile_kinds() const { return {impl_->tile_count[0], impl_->tile_count[1]}; }
uint64_t GpuTransfer::f_tile_entries() const { return impl_->tile_entries; }
std::pair<int, int> GpuTransfer::f_tile_size() { return {RELIGHT_F_TILE_W, RELIGHT_F_TILE / RELIGHT_F_TILE_W}; }
const Buffer& GpuTransfer::d_buffer() const { return *impl_->d; }
const Buffer& GpuTransfer::indirect_buffer() const { return *impl_->out; }
const Buffer* GpuTransfer::probe_ratios() const { return impl_->p_ratios.get(); }

void GpuTransfer::record(Commands& cmd, bool multibounce) {
  Impl& m = *impl_;
  // rows.comp: one subgroup per target (its texel variant: one invocation per target).
  const size_t per_group = std::max<size_t>(1, RELIGHT_WG / m.ctx.subgroup_size());
  auto row_groups = [&](size_t targets) {
    return m.texels ? groups(targets) : static_cast<uint32_t>((targets + per_group - 1) / per_group);
  };
  VkCommandBuffer cb = cmd.handle();
  // Each level reads the scaling coefficients the level below wrote (a barrier between levels).
  auto haar = [&](VkDescriptorSet set, const Buffer& in, const Buffer& coefs) {
    for (size_t l = 0; l < m.levels.size(); ++l) {
      HaarPush p{m.levels[l].first, m.levels[l].second, l == 0 ? 1u : 0u, 0};
      cmd.pass({m.nodes.get(), m.level_list.get(), &in, m.scratch.get()}, {m.scratch.get(), &coefs});
      m.haar.dispatch(cb, set, &p, groups(p.count));
    }
  };
  if (multibounce && m.m_rows > 0) {
    haar(m.haar_d, *m.d, *m.coef_d);
    cmd.timestamp("haar(D)");
    RowsPush mp{static_cast<uint32_t>(m.N), 0, 0, 0};
    cmd.pass({m.m_headers.get(), m.m_words.get(), m.coef_d.get(), m.d.get(), m.m_targets.get()}, {m.dp.get()});
    m.rows.dispatch(cb, m.m_set, &mp, row_groups(m.N));
    cmd.timestamp("M multiply");
  } else {
    // D' = D.
    VkBufferCopy region{0, 0, m.N * 16};
    cmd.pass({m.d.get()}, {m.dp.get()});
    vkCmdCopyBuffer(cb, m.d->handle(), m.dp->handle(), 1, &region);
  }
  haar(m.haar_dp, *m.dp, *m.coef_dp);
  cmd.timestamp("haar(D')");
  if (m.tiles) {
    for (uint32_t k = 0; k < 2; ++k) {
      if (m.tile_count[k] == 0) continue;
      TilesPush tp{m.tile_count[k], m.width, m.grid, 0};
      cmd.pass({m.tile_headers[k].get(), m.tile_indices[k].get(), m.tile_values[k].get(), m.tile_mult[k].get(),
                m.coef_dp.get()},
               {m.out.get()});
      m.tiles->dispatch(cb, m.tile_set[k], &tp, groups(m.tile_count[k]), {k, m.f_values == FValues::Snorm8 ? 1u : 0u});
    }
  } else {
    RowsPush fp{static_cast<uint32_t>(m.pixels), 1, 0, 0};
    cmd.pass({m.f_headers.get(), m.f_words.get(), m.coef_dp.get(), m.d.get(), m.f_targets.get()}, {m.out.get()});
    m.rows.dispatch(cb, m.f_set, &fp, row_groups(m.pixels));
  }
  cmd.timestamp("F multiply");
  if (m.probes) {
    // This frame's truncation bias at the probes, divided out of every pixel.
    RowsPush pp{m.probe_chunks, 0, 0, 0};
    cmd.pass({m.p_headers.get(), m.p_words.get(), m.coef_dp.get(), m.p_zeros.get(), m.p_targets.get()},
             {m.p_values.get()});
    m.rows.dispatch(cb, m.p_rows_set, &pp, row_groups(m.probe_chunks));
    cmd.pass({m.p_values.get(), m.p_pixels.get(), m.p_cells.get(), m.p_chunks.get(), m.out.get()}, {m.p_ratios.get()});
    m.probes->dispatch(cb, m.p_set, nullptr, groups(size_t(kProbeCells) * kProbeCells));
    cmd.timestamp("truncation probes");
  }
}

std::vector<Vec3> GpuTransfer::indirect(const std::vector<Vec3>& D, bool multibounce,
                                        std::vector<std::pair<std::string, double>>* timings) {
  Impl& m = *impl_;
  if (D.size() != m.N) throw Error("GPU: D has the wrong size");
  std::vector<float> d4(m.N * 4, 0.0f);
  for (size_t g = 0; g < m.N; ++g)
    for (int c = 0; c < 3; ++c) d4[g * 4 + c] = D[g][c];
  m.d->upload(d4.data(), d4.size() * 4);

  Commands cmd(m.ctx);
  cmd.begin();
  cmd.timestamp("start");
  record(cmd, multibounce);
  cmd.submit_and_wait();
  if (timings) *timings = cmd.timings();

  std::vector<float> o4(m.pixels * 4);
  m.out->download(o4.data(), o4.size() * 4);
  std::vector<Vec3> out(m.pixels);
  for (size_t p = 0; p < m.pixels; ++p) out[p] = Vec3(o4[p * 4], o4[p * 4 + 1], o4[p * 4 + 2]);
  if (m.p_ratios) {  // (the composite's scaling by the truncation probes' ratios, here on the host)
    std::vector<float> r4(size_t(kProbeCells) * kProbeCells * 4);
    m.p_ratios->download(r4.data(), r4.size() * 4);
    std::vector<Vec3> ratios(size_t(kProbeCells) * kProbeCells);
    for (size_t c = 0; c < ratios.size(); ++c) ratios[c] = Vec3(r4[c * 4], r4[c * 4 + 1], r4[c * 4 + 2]);
    const int W = static_cast<int>(m.width), H = static_cast<int>(m.pixels / m.width);
    scale_by_probe_ratios(ratios, W, H, out.data());
  }
  return out;
}

}  // namespace relight::gpu
