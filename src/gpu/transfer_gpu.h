#pragma once
// The transfer half of a frame on the GPU: Haar(D), D' = D + M D, Haar(D'), the F multiply
// (with negative indirect clamped), all recorded into one command buffer. F, M and the tree
// are uploaded once; per frame only D goes up and the indirect image comes back.
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "gpu/vulkan.h"
#include "transfer/transfer.h"

namespace relight::gpu {

// How the F tiles store their values: Half, the rows' own binary16 (2 bytes a slot and entry);
// Snorm8, 8 bits a slot and entry, each slot's row scaled so its largest |value| is 127, the
// scale folded into the slot's multiplier (half the values' bytes; the error is measured by
// `bench --f-values`). Only the tiles (CPU devices) have the choice: rows.comp reads the rows.
enum class FValues { Half, Snorm8 };
// "half" or "snorm8"; throws Error naming `option` and the value otherwise.
FValues parse_f_values(const std::string& name, const std::string& option);

class GpuTransfer {
 public:
  // Where the row multiplies read through texel buffers (CPU devices), F goes through pixel
  // tiles (shaders/rows_tiles.comp), their values stored as `f_values`, unless `f_tiles` is false
  // (then through rows.comp's texel variant, as M always does).
  GpuTransfer(const Context& ctx, const Transfer& transfer, bool f_tiles = true, FValues f_values = FValues::Half);
  // The tiles' value encoding (Half where F is not in tiles).
  FValues f_values() const;
  ~GpuTransfer();
  // D: direct radiance at gather samples -> indirect radiance per pixel (clamped at 0).
  // `timings` (optional) gets (stage, ms) from GPU timestamps.
  std::vector<Vec3> indirect(const std::vector<Vec3>& D, bool multibounce,
                             std::vector<std::pair<std::string, double>>* timings = nullptr);
  size_t uploaded_bytes() const { return uploaded_; }
  // Bytes the F multiply must stream per frame (row headers, packed words, target offsets,
  // the output), not counting the Haar coefficients it gathers from (they stay in cache).
  size_t f_stream_bytes() const;
  size_t m_stream_bytes() const;
  // Whether the row multiplies read through texel buffers (Context::texel_loads, if they fit).
  bool texel_loads() const;
  // Whether the F multiply runs in pixel tiles (rows_tiles.comp), how many of them are scalar
  // and RGB tiles, and their entries (distinct row indices, padded to multiples of 8) in all.
  bool f_tiles() const;
  std::pair<uint32_t, uint32_t> f_tile_kinds() const;
  uint64_t f_tile_entries() const;
  static std::pair<int, int> f_tile_size();  // a tile's width and height in pixels

  // For a frame recorded by the caller: D lives in d_buffer() (vec4 per gather sample); record()
  // appends the transfer stage; indirect_buffer() then holds vec4 indirect radiance per pixel.
  const Buffer& d_buffer() const;
  const Buffer& indirect_buffer() const;
  // Where F was cut at render time (Transfer::f_probes): the truncation probes' ratios, vec4 a
  // cell (shaders/probes.comp), by which the composite scales indirect_buffer()'s pixels; null
  // otherwise. (indirect() applies them on the host.)
  const Buffer* probe_ratios() const;
  void record(Commands& cmd, bool multibounce);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  size_t uploaded_ = 0;
};

}  // namespace relight::gpu
