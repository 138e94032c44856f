// Shadow-map conventions shared by shadow.vert (writing) and direct.comp (reading).
//
// The maps hold the hardware depth of the nearest occluder, reversed (1 at the near plane, 0 at
// the far plane and where nothing was drawn; depth test GREATER), of the depth along the view's
// forward axis z: a perspective view stores n (f - z) / ((f - n) z), whose float precision is
// relative to z everywhere (reversed-Z), an orthographic one 1 - z / f. No fragment shader
// writes depth, so the rasterizer's early depth test does all the work.

// Clip-space z (w = z for a perspective view, 1 for an orthographic one) of a point at depth z.
float shadow_clip_z(ShadowView v, float z) {
  return v.half_size > 0.0 ? 1.0 - z / v.far_plane
                           : v.near_plane * (v.far_plane - z) / (v.far_plane - v.near_plane);
}

// The value stored for an occluder at depth z (decreasing in z: a point at depth z is lit by
// a texel whose stored value is at most this).
float shadow_stored(ShadowView v, float z) { return v.half_size > 0.0 ? shadow_clip_z(v, z) : shadow_clip_z(v, z) / z; }
