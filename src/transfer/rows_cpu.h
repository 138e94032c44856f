#pragma once
// The CPU path's multiply of packed F and M rows (transfer/transfer.h, decoded as
// transfer/rows_common.h defines) against a Haar-transformed light vector: per row r,
//   value[r] = multiplier[r] * sum_k c_k H[index_k]        (RGB; a scalar row's c_k is one value)
// summed in the row's order, one product and one sum a coefficient and channel (no fused
// multiply-add), so every kernel gives the same bits.
//
// Kernels: `Generic` is the portable C++ (half decode in software, one row at a time);
// `Avx2` (x86-64 with AVX2 and F16C, chosen at run time) converts four rows' halves at once
// with the hardware's conversion and multiplies the four rows side by side (four independent
// sums instead of one chain of dependent adds). Both are bound by instructions a coefficient,
// not by memory: see docs/DESIGN.md "The CPU path's multiplies".
#include <cstddef>
#include <string>
#include <vector>

#include "core/math.h"
#include "transfer/transfer.h"

namespace relight {

// One Haar coefficient's three channels and a pad, 16-byte aligned (one load a coefficient).
struct alignas(16) Coef4 {
  float v[4];
};

// H (3 x N, channel-major, as haar3 makes it) as N Coef4s.
std::vector<Coef4> interleave_rgb(const std::vector<float>& H);

enum class RowKernel { Auto, Generic, Avx2 };

// Whether this CPU runs the Avx2 kernel.
bool row_kernel_avx2_available();
// The kernel Auto picks here, by name ("avx2+f16c" or "generic").
std::string row_kernel_name(RowKernel kernel = RowKernel::Auto);

// value[r] for every row of `rows` (rows.rows() of them, written to `out`), in parallel over
// blocks of rows. Avx2 where the CPU lacks it falls back to Generic.
void multiply_rows_cpu(const RowSet& rows, const std::vector<Coef4>& H, Vec3* out,
                       RowKernel kernel = RowKernel::Auto);

}  // namespace relight
