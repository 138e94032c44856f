#include "transfer/rows_cpu.h"

#include <tbb/parallel_for.h>

#include <algorithm>

#include "transfer/rows_common.h"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define RELIGHT_ROWS_X86 1
#endif

namespace relight {

std::vector<Coef4> interleave_rgb(const std::vector<float>& H) {
  const size_t N = H.size() / 3;
  std::vector<Coef4> out(N);
  for (size_t g = 0; g < N; ++g) out[g] = {{H[g], H[N + g], H[2 * N + g], 0.0f}};
  return out;
}

namespace {

constexpr size_t kBlock = 256;  // rows a task

// One row, the portable way: the reference the other kernels reproduce to the bit.
Vec3 row_generic(const RowSet& F, size_t r, const Coef4* H) {
  const RowInfo& ri = F.info[r];
  float acc[4] = {0, 0, 0, 0};
  if (ri.channels == 1) {
    for (uint64_t w = F.wbegin[r]; w < F.wbegin[r + 1]; ++w) {
      const Coef4& h = H[row_index(F.words[w])];
      const float s = row_scalar(F.words[w]);
      for (int k = 0; k < 4; ++k) acc[k] += h.v[k] * s;
    }
  } else {
    for (uint64_t w = F.wbegin[r]; w < F.wbegin[r + 1]; w += 2) {
      const Coef4& h = H[row_index(F.words[w])];
      const Vec3 c = row_rgb(F.words[w], F.words[w + 1]);
      const float cv[4] = {c.x, c.y, c.z, 0.0f};
      for (int k = 0; k < 4; ++k) acc[k] += cv[k] * h.v[k];
    }
  }
  return Vec3(acc[0], acc[1], acc[2]) * ri.multiplier;
}

void block_generic(const RowSet& F, const Coef4* H, size_t r0, size_t r1, Vec3* out) {
  for (size_t r = r0; r < r1; ++r) out[r] = row_generic(F, r, H);
}

#ifdef RELIGHT_ROWS_X86
#define RELIGHT_AVX2 __attribute__((target("avx2,f16c")))

// (Neither kernel lets the compiler fuse a product into its sum: no "fma" in the targets.)
RELIGHT_AVX2 inline __m128 half4(uint64_t bits) { return _mm_cvtph_ps(_mm_cvtsi64_si128(static_cast<long long>(bits))); }

// Coefficients [w, end) of a row added to acc in order, one at a time.
RELIGHT_AVX2 inline __m128 tail_scalar(const uint32_t* w, const uint32_t* end, const Coef4* H, __m128 acc) {
  for (; w < end; ++w) {
    const __m128 v = _mm_shuffle_ps(half4(*w & 0xffffu), half4(*w & 0xffffu), 0);
    acc = _mm_add_ps(acc, _mm_mul_ps(_mm_load_ps(H[*w >> 16].v), v));
  }
  return acc;
}
RELIGHT_AVX2 inline __m128 tail_rgb(const uint32_t* w, const uint32_t* end, const Coef4* H, __m128 acc) {
  for (; w < end; w += 2) {
    // Halves R (a's low 16 bits), G (b's high), B (b's low), 0: one conversion.
    const uint64_t bits = uint64_t((w[0] & 0xffffu) | (w[1] & 0xffff0000u)) | uint64_t(w[1] & 0xffffu) << 32;
    acc = _mm_add_ps(acc, _mm_mul_ps(half4(bits), _mm_load_ps(H[w[0] >> 16].v)));
  }
  return acc;
}

RELIGHT_AVX2 inline Vec3 finish(__m128 acc, const RowInfo& ri) {
  alignas(16) float a[4];
  _mm_store_ps(a, acc);
  return Vec3(a[0], a[1], a[2]) * ri.multiplier;
}

RELIGHT_AVX2 void block_avx2(const RowSet& F, const Coef4* H, size_t r0, size_t r1, Vec3* out) {
  const uint32_t* words = F.words.data();
  size_t r = r0;
  // Four scalar rows side by side over their common length: their k-th coefficients' halves
  // packed into one 64-bit lane by integer operations and converted together; four sums.
  // (Measured against staging eight decoded coefficients a row through memory, and against
  // one row at a time: this was the fastest, ~1.7 cycles a coefficient on one core here.)
  for (; r + 4 <= r1; r += 4) {
    bool scalar = true;
    for (size_t j = 0; j < 4; ++j) scalar = scalar && F.info[r + j].channels == 1;
    if (!scalar) {
      for (size_t j = 0; j < 4; ++j) {
        const RowInfo& ri = F.info[r + j];
        const uint32_t *b = words + F.wbegin[r + j], *e = words + F.wbegin[r + j + 1];
        out[r + j] = finish(ri.channels == 1 ? tail_scalar(b, e, H, _mm_setzero_ps()) : tail_rgb(b, e, H, _mm_setzero_ps()), ri);
      }
      continue;
    }
    const uint32_t *p0 = words + F.wbegin[r], *p1 = words + F.wbegin[r + 1], *p2 = words + F.wbegin[r + 2],
                   *p3 = words + F.wbegin[r + 3];
    size_t n = SIZE_MAX;
    for (size_t j = 0; j < 4; ++j) n = std::min<size_t>(n, F.wbegin[r + j + 1] - F.wbegin[r + j]);
    __m128 a0 = _mm_setzero_ps(), a1 = a0, a2 = a0, a3 = a0;
    size_t k = 0;
    for (; k < n; ++k) {
      const uint32_t w0 = p0[k], w1 = p1[k], w2 = p2[k], w3 = p3[k];
      const uint64_t bits = uint64_t((w0 & 0xffffu) | (w1 << 16)) | uint64_t((w2 & 0xffffu) | (w3 << 16)) << 32;
      const __m128 v = half4(bits);
      a0 = _mm_add_ps(a0, _mm_mul_ps(_mm_load_ps(H[w0 >> 16].v), _mm_shuffle_ps(v, v, 0x00)));
      a1 = _mm_add_ps(a1, _mm_mul_ps(_mm_load_ps(H[w1 >> 16].v), _mm_shuffle_ps(v, v, 0x55)));
      a2 = _mm_add_ps(a2, _mm_mul_ps(_mm_load_ps(H[w2 >> 16].v), _mm_shuffle_ps(v, v, 0xaa)));
      a3 = _mm_add_ps(a3, _mm_mul_ps(_mm_load_ps(H[w3 >> 16].v), _mm_shuffle_ps(v, v, 0xff)));
    }
    const uint32_t* p[4] = {p0, p1, p2, p3};
    __m128 acc[4] = {a0, a1, a2, a3};
    for (size_t j = 0; j < 4; ++j) {
      const uint32_t* e = words + F.wbegin[r + j + 1];
      out[r + j] = finish(tail_scalar(p[j] + k, e, H, acc[j]), F.info[r + j]);
    }
  }
  for (; r < r1; ++r) {
    const RowInfo& ri = F.info[r];
    const uint32_t *b = words + F.wbegin[r], *e = words + F.wbegin[r + 1];
    out[r] = finish(ri.channels == 1 ? tail_scalar(b, e, H, _mm_setzero_ps()) : tail_rgb(b, e, H, _mm_setzero_ps()), ri);
  }
}
#endif

}  // namespace

bool row_kernel_avx2_available() {
#ifdef RELIGHT_ROWS_X86
  static const bool ok = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("f16c");
  return ok;
#else
  return false;
#endif
}

namespace {
bool use_avx2(RowKernel kernel) { return kernel != RowKernel::Generic && row_kernel_avx2_available(); }
}  // namespace

std::string row_kernel_name(RowKernel kernel) { return use_avx2(kernel) ? "avx2+f16c" : "generic"; }

void multiply_rows_cpu(const RowSet& rows, const std::vector<Coef4>& H, Vec3* out, RowKernel kernel) {
  [[maybe_unused]] const bool avx2 = use_avx2(kernel);
  const Coef4* h = H.data();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, rows.rows(), kBlock), [&](const auto& range) {
#ifdef RELIGHT_ROWS_X86
    if (avx2) {
      block_avx2(rows, h, range.begin(), range.end(), out);
      return;
    }
#endif
    block_generic(rows, h, range.begin(), range.end(), out);
  });
}

}  // namespace relight
