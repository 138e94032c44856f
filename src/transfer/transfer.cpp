#include "transfer/transfer.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/fileio.h"
#include "transfer/half.h"

namespace relight {

size_t RowSet::coefficients() const {
  size_t n = 0;
  for (size_t r = 0; r < rows(); ++r) n += coefficients(r);
  return n;
}

void RowSet::append(const RowInfo& ri, const std::vector<uint32_t>& row_words) {
  info.push_back(ri);
  words.insert(words.end(), row_words.begin(), row_words.end());
  wbegin.push_back(words.size());
}

void RowSet::append(const RowSet& o, size_t r) {
  info.push_back(o.info[r]);
  words.insert(words.end(), o.words.begin() + o.wbegin[r], o.words.begin() + o.wbegin[r + 1]);
  wbegin.push_back(words.size());
}

std::vector<uint32_t> RowSet::target_first(size_t targets, const std::string& what) const {
  std::vector<uint32_t> first(targets + 1, 0);
  for (const RowInfo& ri : info) {
    if (ri.target >= targets) throw Error(what + ": a row's target " + std::to_string(ri.target) + " is outside 0-" +
                                          std::to_string(targets) + " (not this film's transfer)");
    first[ri.target + 1]++;
  }
  for (size_t t = 0; t < targets; ++t) first[t + 1] += first[t];
  return first;
}

RowSet RowSet::truncated(size_t K, const std::vector<float>& fold) const {
  RowSet out;
  out.info = info;
  out.wbegin.reserve(wbegin.size());
  for (size_t r = 0; r < rows(); ++r) {
    const uint64_t step = info[r].channels == 1 ? 1 : 2;
    const uint64_t all = coefficients(r), n = std::min<uint64_t>(K, all);
    const size_t first = out.words.size();
    out.words.insert(out.words.end(), words.begin() + wbegin[r], words.begin() + wbegin[r] + n * step);
    if (n < all) {  // the share of the row's energy kept: of what was stored, the prefix's
      double kept = 0, stored = 0;
      for (uint64_t k = 0; k < all; ++k) {
        const uint64_t w = wbegin[r] + k * step;
        const Vec3 v = step == 1 ? Vec3(row_scalar(words[w])) : row_rgb(words[w], words[w + 1]);
        const double e = double(v.x) * v.x + double(v.y) * v.y + double(v.z) * v.z;
        stored += e, kept += k < n ? e : 0;
      }
      if (stored > 0) out.info[r].kept = float(info[r].kept * kept / stored);
    }
    if (!fold.empty() && n > 0 && n < all && row_index(words[wbegin[r]]) == 0) {
      // The cut coefficients' expected contribution, into the root's (the row's first).
      double tail[3] = {0, 0, 0};
      for (uint64_t k = n; k < all; ++k) {
        const uint64_t w = wbegin[r] + k * step;
        const float m = fold[row_index(words[w])];
        const Vec3 v = step == 1 ? Vec3(row_scalar(words[w])) : row_rgb(words[w], words[w + 1]);
        for (int c = 0; c < 3; ++c) tail[c] += double(v[c]) * m;
      }
      uint32_t* root = &out.words[first];
      const Vec3 v0 = step == 1 ? Vec3(row_scalar(root[0])) : row_rgb(root[0], root[1]);
      auto h = [&](int c) { return float_to_half(std::clamp(float(v0[c] + tail[c]), -65504.0f, 65504.0f)); };
      root[0] = pack_scalar(0, h(0));
      if (step == 2) root[1] = uint32_t(h(1)) << 16 | h(2);
    }
    out.wbegin.push_back(out.words.size());
  }
  return out;
}

uint64_t scene_hash(const Scene& s) {
  uint64_t h = 0xcbf29ce484222325ULL;
  auto bytes = [&](const void* p, size_t n) { h = fnv1a(p, n, h); };
  auto vec = [&](const auto& v) {
    uint64_t n = v.size();
    bytes(&n, sizeof n);
    if (n) bytes(v.data(), n * sizeof(v[0]));
  };
  vec(s.positions);
  vec(s.normals);
  vec(s.uvs);
  vec(s.triangles);
  for (const Material& m : s.materials) {
    bytes(&m.base_color, sizeof m.base_color);
    bytes(&m.metallic, sizeof(float));
    bytes(&m.roughness, sizeof(float));
    bytes(&m.specular, sizeof(float));
    bytes(&m.base_color_texture, sizeof(int));
    // (Hashed only where set, so that the scenes without them keep the hashes they had.)
    if (!m.base_color_uv.identity()) bytes(&m.base_color_uv, sizeof m.base_color_uv);
    if (m.metallic_roughness_texture >= 0) {
      bytes(&m.metallic_roughness_texture, sizeof(int));
      bytes(&m.metallic_roughness_uv, sizeof m.metallic_roughness_uv);
    }
  }
  for (const Texture& t : s.textures) {
    vec(t.texels);
    // (Hashed only where not the default, so that the scenes without them keep their hashes.)
    if (t.wrap_s != Texture::Wrap::Repeat || t.wrap_t != Texture::Wrap::Repeat) {
      bytes(&t.wrap_s, sizeof t.wrap_s);
      bytes(&t.wrap_t, sizeof t.wrap_t);
    }
  }
  bytes(&s.camera, sizeof s.camera);
  bytes(&s.film.width, sizeof(int));
  bytes(&s.film.height, sizeof(int));
  // Not the environment: no transfer depends on its radiance or rotation (the transfer path
  // carries local lights; an environment mode projects the map per frame), so swapping or
  // turning the map must not invalidate the precompute.
  return h;
}

namespace {

constexpr char kMagic[8] = {'R', 'L', 'X', 'F', 'E', 'R', 0, 0};
enum Tag : uint32_t { kHead = 1, kView = 2, kGather = 3, kFRows = 4, kMRows = 5, kEnv = 6, kEnvCpca = 7 };

void put_rows(ByteWriter& w, const RowSet& r) {
  w.put_vector(r.info);
  w.put_vector(r.wbegin);
  w.put_vector(r.words);
}

RowSet get_rows(ByteReader& rd, const std::string& file, const char* what, size_t gather_count) {
  RowSet r;
  r.info = rd.get_vector<RowInfo>();
  r.wbegin = rd.get_vector<uint64_t>();
  r.words = rd.get_vector<uint32_t>();
  bool ok = r.wbegin.size() == r.info.size() + 1 && r.wbegin.front() == 0 &&
            r.wbegin.back() == r.words.size();
  for (size_t i = 0; ok && i < r.info.size(); ++i) {
    const uint32_t ch = r.info[i].channels;
    ok = r.wbegin[i + 1] >= r.wbegin[i] && (ch == 1 || ch == 3);
    if (!ok) break;
    const uint64_t step = ch == 1 ? 1 : 2;
    ok = (r.wbegin[i + 1] - r.wbegin[i]) % step == 0;
    for (uint64_t w = r.wbegin[i]; ok && w < r.wbegin[i + 1]; w += step) ok = row_index(r.words[w]) < gather_count;
  }
  if (!ok) fail(file, what, "row data are inconsistent");
  return r;
}

// The file's first 16 bytes (of `size`): magic and version checked; returns the section count.
uint32_t check_file_head(const uint8_t* head, size_t size, const std::string& file) {
  if (size < 16 || std::memcmp(head, kMagic, 8) != 0) fail(file, "", "not a relight transfer file (bad magic)");
  uint32_t version, count;
  std::memcpy(&version, head + 8, 4);
  std::memcpy(&count, head + 12, 4);
  if (version != kTransferVersion)
    fail(file, "", "transfer format version " + std::to_string(version) +
                       " is not supported by this build (it reads version " +
                       std::to_string(kTransferVersion) + "); rerun relight precompute");
  return count;
}

}  // namespace

void save_transfer(const std::filesystem::path& path, const Transfer& t) {
  if (t.f_probes) throw Error(path.string() + ": a transfer cut at render time (with its truncation probes) is not a file's (save the transfer it was cut from)");
  if (t.f_grid) throw Error(path.string() + ": a quality level's coarse-grid transfer is not a file's (save the transfer it was cut from)");
  std::vector<std::pair<uint32_t, ByteWriter>> sections(5);
  sections[0].first = kHead;
  sections[0].second.put(t.scene_hash);
  sections[0].second.put(t.settings);
  sections[0].second.put(t.total_rows);
  sections[0].second.put(t.row_begin);
  sections[0].second.put(t.row_end);
  sections[1].first = kView;
  put_view_samples(sections[1].second, t.view);
  sections[2].first = kGather;
  sections[2].second.put(t.gather.spacing);
  sections[2].second.put_vector(t.gather.samples);
  sections[2].second.put_vector(t.gather.nodes);
  sections[2].second.put_vector(t.prior_mean);
  sections[3].first = kFRows;
  put_rows(sections[3].second, t.F);
  sections[4].first = kMRows;
  put_rows(sections[4].second, t.M);
  if (t.env.present()) {  // (optional: a transfer without it is as before)
    sections.emplace_back();
    sections.back().first = kEnv;
    ByteWriter& w = sections.back().second;
    w.put(t.env.order);
    w.put(t.env.paths);
    w.put(t.env.bounces);
    w.put(t.env.pixel_begin);
    w.put(t.env.pixel_end);
    w.put_vector(t.env.coeffs);
  }
  if (t.env_cpca.present()) {  // (the environment part compressed: its coefficients above are empty)
    sections.emplace_back();
    sections.back().first = kEnvCpca;
    ByteWriter& w = sections.back().second;
    const CpcaTransfer& c = t.env_cpca;
    w.put(c.order);
    w.put(c.vectors);
    w.put(c.paths);
    w.put(c.bounces);
    w.put(c.pixel_begin);
    w.put(c.pixel_end);
    w.put_vector(c.basis);
    w.put_vector(c.cluster);
    w.put_vector(c.weights);
  }
  atomic_write(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out.write(kMagic, 8);
    uint32_t head[2] = {kTransferVersion, static_cast<uint32_t>(sections.size())};
    out.write(reinterpret_cast<const char*>(head), sizeof head);
    for (const auto& [tag, w] : sections) {
      const auto& b = w.bytes();
      uint32_t th[2] = {tag, 0};
      uint64_t sz[2] = {b.size(), fnv1a(b.data(), b.size())};
      out.write(reinterpret_cast<const char*>(th), sizeof th);
      out.write(reinterpret_cast<const char*>(sz), sizeof sz);
      out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
    }
    out.close();
    if (!out) fail(path.string(), "", "write failed (disk full?)");
  });
}

Transfer load_transfer(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) fail(file, "", "cannot open transfer file");
  std::vector<uint8_t> data(static_cast<size_t>(in.tellg()));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(data.data()), static_cast<std::streamsize>(data.size()));
  const uint32_t count = check_file_head(data.data(), data.size(), file);
  Transfer t;
  size_t pos = 16;
  bool seen[8] = {};
  for (uint32_t s = 0; s < count; ++s) {
    if (data.size() - pos < 24) fail(file, "", "file is truncated (section header)");
    uint32_t tag;
    uint64_t size, sum;
    std::memcpy(&tag, data.data() + pos, 4);
    std::memcpy(&size, data.data() + pos + 8, 8);
    std::memcpy(&sum, data.data() + pos + 16, 8);
    pos += 24;
    if (size > data.size() - pos) fail(file, "", "file is truncated");
    const uint8_t* p = data.data() + pos;
    const char* names[] = {"?", "header", "view samples", "gather samples", "F rows", "M rows", "environment",
                           "environment (CPCA)"};
    const char* name = tag >= 1 && tag <= 7 ? names[tag] : "unknown section";
    if (tag >= 1 && tag <= 7 && seen[tag]) fail(file, name, "section appears twice");
    if (fnv1a(p, size) != sum) fail(file, name, "checksum mismatch: the file is corrupted");
    ByteReader r(p, size, file);
    switch (tag) {
      case kHead:
        t.scene_hash = r.get<uint64_t>();
        t.settings = r.get<PrecomputeSettings>();
        t.total_rows = r.get<uint32_t>();
        t.row_begin = r.get<uint32_t>();
        t.row_end = r.get<uint32_t>();
        break;
      case kView:
        t.view = get_view_samples(r, file);
        break;
      case kGather:
        t.gather.spacing = r.get<float>();
        t.gather.samples = r.get_vector<GatherSample>();
        t.gather.nodes = r.get_vector<GatherNode>();
        t.prior_mean = r.get_vector<float>();
        break;
      case kFRows:
        t.F = get_rows(r, file, name, t.gather.samples.size());
        break;
      case kMRows:
        t.M = get_rows(r, file, name, t.gather.samples.size());
        break;
      case kEnv:
        t.env.order = r.get<int32_t>();
        t.env.paths = r.get<int32_t>();
        t.env.bounces = r.get<int32_t>();
        t.env.pixel_begin = r.get<uint32_t>();
        t.env.pixel_end = r.get<uint32_t>();
        if (t.env.order < 1 || t.env.order > 16 || t.env.paths < 1 || t.env.bounces < 0 ||
            t.env.pixel_end < t.env.pixel_begin)
          fail(file, name, "settings are impossible: the file is corrupted");
        t.env.coeffs = r.get_vector<float>();
        if (!t.env.coeffs.empty() && t.env.coeffs.size() != t.env.rows() * t.env.stride())
          fail(file, name, "coefficient count is inconsistent with its pixels");
        break;
      case kEnvCpca: {
        CpcaTransfer& c = t.env_cpca;
        c.order = r.get<int32_t>();
        c.vectors = r.get<int32_t>();
        c.paths = r.get<int32_t>();
        c.bounces = r.get<int32_t>();
        c.pixel_begin = r.get<uint32_t>();
        c.pixel_end = r.get<uint32_t>();
        c.basis = r.get_vector<float>();
        c.cluster = r.get_vector<uint16_t>();
        c.weights = r.get_vector<float>();
        if (c.order < 1 || c.order > 16 || c.vectors < 0 || c.pixel_end < c.pixel_begin || c.cluster.size() != c.rows() ||
            c.weights.size() != c.rows() * size_t(c.vectors) || c.basis.size() % ((size_t(c.vectors) + 1) * c.stride()) != 0)
          fail(file, name, "sizes are inconsistent: the file is corrupted");
        for (uint16_t k : c.cluster)
          if (k != kNoCluster && k >= c.clusters()) fail(file, name, "cluster index out of range");
        break;
      }
      default:
        fail(file, "", "unknown section " + std::to_string(tag));
    }
    if (!r.at_end()) fail(file, name, "section has trailing data");
    if (tag <= 7) seen[tag] = true;
    pos += size;
  }
  for (int k = 1; k <= 5; ++k)
    if (!seen[k]) fail(file, "", "file is missing a section");
  if (pos != data.size()) fail(file, "", "trailing data after the last section");
  if (!t.prior_mean.empty() && t.prior_mean.size() != t.gather.samples.size())
    fail(file, "gather samples", "the lighting prior's mean has " + std::to_string(t.prior_mean.size()) +
                                     " values for " + std::to_string(t.gather.samples.size()) + " gather samples");
  for (float m : t.prior_mean)
    if (!std::isfinite(m)) fail(file, "gather samples", "the lighting prior's mean is not finite");
  for (const GatherSample& g : t.gather.samples) {
    const Brdf& b = g.brdf;
    bool ok = is_finite(b.diffuse) && is_finite(b.f0) && std::isfinite(b.f90) && std::isfinite(b.spec_d) &&
              b.alpha >= kMinAlpha && b.alpha <= 1;
    if (!ok) fail(file, "gather samples", "a gather sample's BRDF is not finite or its GGX alpha is outside [0.002, 1]");
  }
  if (t.gather.nodes.size() + 1 != 2 * t.gather.samples.size())
    fail(file, "gather samples", "hierarchy is inconsistent");
  for (const auto& nd : t.gather.nodes)
    if (nd.first + uint64_t(nd.count) > t.gather.samples.size() ||
        nd.left >= int32_t(t.gather.nodes.size()) || nd.right >= int32_t(t.gather.nodes.size()))
      fail(file, "gather samples", "hierarchy is inconsistent");
  if (t.row_end < t.row_begin || t.row_end > t.total_rows ||
      t.F.rows() + t.M.rows() + t.env.rows() != t.row_end - t.row_begin)
    fail(file, "header", "row range is inconsistent with the rows present");
  if (t.env.present() && t.env.pixel_end > static_cast<uint32_t>(t.view.width * t.view.height))
    fail(file, "environment", "pixel range is outside the film");
  if (t.env.present() && t.env.coeffs.empty() &&
      (!t.env_cpca.present() || t.env_cpca.order != t.env.order || t.env_cpca.pixel_begin != t.env.pixel_begin ||
       t.env_cpca.pixel_end != t.env.pixel_end))
    fail(file, "environment", "has no coefficients and no CPCA section of its pixels");
  if (t.env_cpca.present() && !t.env.present()) fail(file, "environment (CPCA)", "without the environment section");
  for (const auto& ri : t.F.info)
    if (ri.target >= static_cast<uint32_t>(t.view.width * t.view.height))
      fail(file, "F rows", "pixel index out of range");
  for (const auto& ri : t.M.info)
    if (ri.target >= t.gather.samples.size()) fail(file, "M rows", "gather index out of range");
  return t;
}

std::pair<int, int> transfer_film_size(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) fail(file, "", "cannot open transfer file");
  const uint64_t size = static_cast<uint64_t>(in.tellg());
  uint8_t head[16] = {};
  in.seekg(0);
  in.read(reinterpret_cast<char*>(head), sizeof head);
  const uint32_t count = check_file_head(head, in ? size : 0, file);
  uint64_t pos = 16;
  for (uint32_t s = 0; s < count; ++s) {
    uint32_t th[2];
    uint64_t sz[2];
    in.seekg(static_cast<std::streamoff>(pos));
    in.read(reinterpret_cast<char*>(th), sizeof th);
    in.read(reinterpret_cast<char*>(sz), sizeof sz);
    if (!in || size - pos < 24) fail(file, "", "file is truncated (section header)");
    pos += 24;
    if (sz[0] > size - pos) fail(file, "", "file is truncated");
    if (th[0] == kView) {
      int32_t wh[2] = {0, 0};
      in.read(reinterpret_cast<char*>(wh), sizeof wh);
      if (!in || sz[0] < sizeof wh) fail(file, "view samples", "file is truncated");
      if (wh[0] <= 0 || wh[1] <= 0 || wh[0] > Film::kMaxSize || wh[1] > Film::kMaxSize)
        fail(file, "view samples",
             "film size " + std::to_string(wh[0]) + "x" + std::to_string(wh[1]) + " is impossible: the file is corrupted");
      return {wh[0], wh[1]};
    }
    pos += sz[0];
  }
  fail(file, "", "file is missing a section");
}

void check_transfer_scene(const Transfer& t, const Scene& scene, const std::string& file) {
  const std::string film = std::to_string(scene.film.width) + "x" + std::to_string(scene.film.height);
  if (t.view.width != scene.film.width || t.view.height != scene.film.height)
    fail(file, "",
         "this transfer was made at " + std::to_string(t.view.width) + "x" + std::to_string(t.view.height) +
             ", not at the " + film + " asked for (leave out --width/--height to render at the transfer's size, "
             "or rerun relight precompute at " + film + ")");
  if (t.scene_hash != scene_hash(scene))
    fail(file, "",
         "this transfer was made for another scene, camera or material set than " + scene.source +
             " (rerun relight precompute)");
}

void check_transfer_for(const Transfer& t, const Scene& scene, const std::string& file) {
  check_transfer_scene(t, scene, file);
  if (!t.complete())
    fail(file, "", "this is a slice (rows " + std::to_string(t.row_begin) + ":" +
                       std::to_string(t.row_end) + " of " + std::to_string(t.total_rows) +
                       "); join the slices with relight merge");
}

Transfer merge_transfers(std::vector<Transfer> parts, const std::vector<std::string>& names) {
  if (parts.empty()) throw Error("merge: no input files");
  std::vector<size_t> order(parts.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return parts[a].row_begin < parts[b].row_begin; });
  const Transfer& first = parts[order[0]];
  Transfer out;
  out.scene_hash = first.scene_hash;
  out.settings = first.settings;
  out.total_rows = first.total_rows;
  out.row_begin = 0;
  out.row_end = first.total_rows;
  out.view = first.view;
  out.gather = first.gather;
  out.prior_mean = first.prior_mean;
  uint32_t next = 0;
  for (size_t oi : order) {
    const Transfer& p = parts[oi];
    const std::string& name = names[oi];
    if (p.scene_hash != first.scene_hash || p.total_rows != first.total_rows ||
        std::memcmp(&p.settings, &first.settings, sizeof p.settings) != 0)
      fail(name, "", "was made for another scene or with other settings than " + names[order[0]]);
    if (p.row_begin != next)
      fail(name, "", p.row_begin < next ? "overlaps the rows of another slice"
                                        : "leaves rows " + std::to_string(next) + ":" +
                                              std::to_string(p.row_begin) + " uncovered");
    for (size_t r = 0; r < p.F.rows(); ++r) out.F.append(p.F, r);
    for (size_t r = 0; r < p.M.rows(); ++r) out.M.append(p.M, r);
    if (p.env_cpca.present())
      fail(name, "environment (CPCA)", "a compressed slice cannot be merged: merge the slices, then compress (merge --env-cpca)");
    if (p.env.present()) {  // (slices in row order: their pixel ranges follow each other)
      if (!out.env.present()) {
        out.env.order = p.env.order, out.env.paths = p.env.paths, out.env.bounces = p.env.bounces;
        out.env.pixel_begin = out.env.pixel_end = p.env.pixel_begin;
      }
      if (p.env.order != out.env.order || p.env.paths != out.env.paths || p.env.bounces != out.env.bounces)
        fail(name, "environment", "was made with other environment settings than the slices before it");
      if (p.env.pixel_begin != out.env.pixel_end) fail(name, "environment", "pixel range does not follow the slice before");
      out.env.coeffs.insert(out.env.coeffs.end(), p.env.coeffs.begin(), p.env.coeffs.end());
      out.env.pixel_end = p.env.pixel_end;
    }
    next = p.row_end;
  }
  if (next != out.total_rows)
    fail(names[order.back()], "", "rows " + std::to_string(next) + ":" + std::to_string(out.total_rows) +
                                      " are not covered by any slice");
  if (out.env.present() && out.env.pixel_begin != 0)
    fail(names[order[0]], "environment", "the first pixels' rows are missing");
  return out;
}

std::string describe_transfer(const Transfer& t) {
  std::ostringstream o;
  auto mb = [](size_t b) { return static_cast<double>(b) / (1 << 20); };
  auto mib = [](size_t b) {
    char text[32];
    std::snprintf(text, sizeof text, "%.2f MiB", static_cast<double>(b) / (1 << 20));
    return std::string(text);
  };
  auto kept = [](const RowSet& r) {
    double num = 0, den = 0;
    for (const auto& ri : r.info) num += ri.norm * ri.norm * (1 - ri.kept), den += ri.norm * ri.norm;
    return den > 0 ? std::sqrt(num / den) : 0.0;
  };
  const PrecomputeSettings& s = t.settings;
  size_t glossy = 0;
  for (const auto& ri : t.F.info) glossy += ri.channels == 3;
  o << "film:            " << t.view.width << "x" << t.view.height << ", " << t.view.spp
    << " view samples per pixel (" << t.view.background_count() << " background), " << t.view.chains()
    << " specular chain ends (roughness below " << s.chain_roughness << "), " << t.view.dense()
    << " dense samples\n"
    << "gather samples:  " << t.gather.samples.size() << " (spacing " << t.gather.spacing << ")\n"
    << "settings:        paths " << s.paths << "/pixel, " << s.gather_paths << "/gather sample, bounces "
    << s.bounces << ", K " << (s.coeffs ? std::to_string(s.coeffs) : "all") << " (F), "
    << (s.coeffs_m ? std::to_string(s.coeffs_m) : "all") << " (M), kernel " << s.kernel_radius
    << " spacings, seed " << s.seed << "\n"
    << "rows:            " << t.row_begin << ":" << t.row_end << " of " << t.total_rows
    << (t.complete() ? " (complete)" : " (slice)") << "\n"
    << "F:               " << t.F.rows() << " rows (" << glossy << " RGB: glossy or mixed), " << t.F.coefficients()
    << " coefficients, " << mb(t.F.bytes()) << " MiB\n"
    << "M:               " << t.M.rows() << " rows, " << t.M.coefficients() << " coefficients, "
    << mb(t.M.bytes()) << " MiB\n"
    << "truncation:      dropped energy (relative L2 of dropped coefficients) F " << kept(t.F)
    << ", M " << kept(t.M) << "\n"
    << "environment:     "
    << (t.env.present() ? "SH order " + std::to_string(t.env.order) + " (" + std::to_string(t.env.order * t.env.order) +
                              " coefficients, RGB), pixels " + std::to_string(t.env.pixel_begin) + ":" +
                              std::to_string(t.env.pixel_end) + ", " + std::to_string(t.env.paths) + " paths/pixel, " +
                              std::to_string(t.env.bounces) + " bounces, " +
                              (t.env.coeffs.empty() ? std::string("stored CPCA-compressed") : mib(t.env.bytes()))
                        : std::string("none (precompute --env-order N adds it)"))
    << "\n"
    << (t.env_cpca.present()
            ? "environment CPCA: " + std::to_string(t.env_cpca.clusters()) + " clusters x " +
                  std::to_string(t.env_cpca.vectors) + " vectors, " + mib(t.env_cpca.bytes()) + "\n"
            : std::string())
    << "scene hash:      " << std::hex << t.scene_hash << std::dec << "\n";
  return o.str();
}

}  // namespace relight
