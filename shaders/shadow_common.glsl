// Shadow-map conventions shared by shadow.frag (writing) and direct.comp (reading).

// The stored depth is distance / depth_range: radial distances reach sqrt(3) far_plane in a
// face's corners, so a perspective face's range is 2 far_plane.
float depth_range(ShadowView v) { return v.half_size > 0.0 ? v.far_plane : 2.0 * v.far_plane; }

// The distance a view's depth measures, for a point at `d` from its eye.
float shadow_distance(ShadowView v, vec3 d) { return v.half_size > 0.0 ? dot(d, v.forward) : length(d); }
