#pragma once
// IEEE 754 binary16 conversion (round to nearest even), for compact transfer coefficients.
// GLSL reads the same bits with unpackHalf2x16.
#include <cstdint>
#include <cstring>

namespace relight {

inline uint16_t float_to_half(float f) {
  uint32_t x;
  std::memcpy(&x, &f, 4);
  uint32_t sign = (x >> 16) & 0x8000u;
  uint32_t exp = (x >> 23) & 0xffu;
  uint32_t mant = x & 0x7fffffu;
  if (exp == 0xff) return static_cast<uint16_t>(sign | 0x7c00u | (mant ? 0x200u : 0));
  int e = static_cast<int>(exp) - 127 + 15;
  if (e >= 31) return static_cast<uint16_t>(sign | 0x7c00u);  // overflow -> inf
  if (e <= 0) {
    if (e < -10) return static_cast<uint16_t>(sign);
    mant |= 0x800000u;
    uint32_t shift = static_cast<uint32_t>(14 - e);
    uint32_t h = mant >> shift;
    uint32_t rem = mant & ((1u << shift) - 1), half = 1u << (shift - 1);
    if (rem > half || (rem == half && (h & 1))) ++h;
    return static_cast<uint16_t>(sign | h);
  }
  uint32_t h = (static_cast<uint32_t>(e) << 10) | (mant >> 13);
  uint32_t rem = mant & 0x1fffu;
  if (rem > 0x1000u || (rem == 0x1000u && (h & 1))) ++h;  // may carry into the exponent: fine
  return static_cast<uint16_t>(sign | h);
}

inline float half_to_float(uint16_t h) {
  uint32_t sign = (h & 0x8000u) << 16, exp = (h >> 10) & 0x1fu, mant = h & 0x3ffu, x;
  if (exp == 0) {
    if (mant == 0) {
      x = sign;
    } else {
      int e = -1;
      do {
        ++e;
        mant <<= 1;
      } while (!(mant & 0x400u));
      x = sign | (static_cast<uint32_t>(127 - 15 - e) << 23) | ((mant & 0x3ffu) << 13);
    }
  } else if (exp == 31) {
    x = sign | 0x7f800000u | (mant << 13);
  } else {
    x = sign | ((exp + 127 - 15) << 23) | (mant << 13);
  }
  float f;
  std::memcpy(&f, &x, 4);
  return f;
}

// half_to_float without branches, to the bit on every one of the 65536 values (tested), for
// loops the compiler vectorises. Normal halves by integer arithmetic alone (the exponent
// rebiased, the mantissa moved); subnormal ones as their integer mantissa times 2^-24, exact,
// with a normal float operand and result, so that a thread whose MXCSR flushes subnormals
// (Embree sets DAZ and FTZ on the TBB workers it runs on) decodes them the same; infinities and
// NaNs given the all-ones exponent; then the sign.
inline float half_to_float_scaled(uint16_t h) {
  const uint32_t exp = h & 0x7c00u, mant = h & 0x3ffu;
  const uint32_t normal = ((h & 0x7fffu) << 13) + (112u << 23);
  const float sub = static_cast<float>(mant) * 0x1p-24f;
  uint32_t sub_bits;
  std::memcpy(&sub_bits, &sub, 4);
  uint32_t x = exp == 0 ? sub_bits : exp == 0x7c00u ? 0x7f800000u | (mant << 13) : normal;
  x |= static_cast<uint32_t>(h & 0x8000u) << 16;
  float f;
  std::memcpy(&f, &x, 4);
  return f;
}

}  // namespace relight
