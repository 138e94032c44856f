#include "core/math.h"

namespace relight {

float Mat4::det3() const {
  return m[0][0] * (m[1][1] * m[2][2] - m[2][1] * m[1][2]) -
         m[1][0] * (m[0][1] * m[2][2] - m[2][1] * m[0][2]) +
         m[2][0] * (m[0][1] * m[1][2] - m[1][1] * m[0][2]);
}

Mat4 Mat4::normal_matrix() const {
  // Cofactor matrix of the 3x3 part equals det * inverse-transpose. Its scale does not matter
  // for normals (they are renormalized), and the cofactor form never divides by zero; its sign
  // does: times sign(det), so a mirroring transform (det < 0) keeps normals outward.
  Mat4 r = identity();
  auto a = [&](int row, int col) { return m[col][row]; };
  const float sign = det3() < 0 ? -1.0f : 1.0f;
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) {
      int r0 = (row + 1) % 3, r1 = (row + 2) % 3, c0 = (col + 1) % 3, c1 = (col + 2) % 3;
      r.m[col][row] = sign * (a(r0, c0) * a(r1, c1) - a(r0, c1) * a(r1, c0));
    }
  return r;
}

Mat4 Mat4::translate(const Vec3& t) {
  Mat4 r = identity();
  r.m[3][0] = t.x;
  r.m[3][1] = t.y;
  r.m[3][2] = t.z;
  return r;
}

Mat4 Mat4::scale(const Vec3& s) {
  Mat4 r = identity();
  r.m[0][0] = s.x;
  r.m[1][1] = s.y;
  r.m[2][2] = s.z;
  return r;
}

Mat4 Mat4::rotate_quat(float x, float y, float z, float w) {
  Mat4 r = identity();
  r.m[0][0] = 1 - 2 * (y * y + z * z);
  r.m[0][1] = 2 * (x * y + z * w);
  r.m[0][2] = 2 * (x * z - y * w);
  r.m[1][0] = 2 * (x * y - z * w);
  r.m[1][1] = 1 - 2 * (x * x + z * z);
  r.m[1][2] = 2 * (y * z + x * w);
  r.m[2][0] = 2 * (x * z + y * w);
  r.m[2][1] = 2 * (y * z - x * w);
  r.m[2][2] = 1 - 2 * (x * x + y * y);
  return r;
}

Mat4 Mat4::rotate_euler_deg(const Vec3& xyz) {
  auto axis = [](int i, float deg) {
    float h = deg * kPi / 360.0f;
    float s = std::sin(h), c = std::cos(h);
    return rotate_quat(i == 0 ? s : 0, i == 1 ? s : 0, i == 2 ? s : 0, c);
  };
  return axis(2, xyz.z) * axis(1, xyz.y) * axis(0, xyz.x);
}

}  // namespace relight
