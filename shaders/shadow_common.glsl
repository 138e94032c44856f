// Shadow-map conventions shared by shadow.vert/frag (writing) and direct.comp (reading).

// The stored depth is distance / depth_range: radial distances reach sqrt(3) far_plane in a
// face's corners, so a perspective face's range is 2 far_plane.
float depth_range(ShadowView v) { return v.half_size > 0.0 ? v.far_plane : 2.0 * v.far_plane; }

// The distance a view's depth measures, for a point at `d` from its eye: along forward for an
// orthographic view, radial for a perspective one.
float view_distance(bool orthographic, vec3 forward, vec3 d) { return orthographic ? dot(d, forward) : length(d); }
float shadow_distance(ShadowView v, vec3 d) { return view_distance(v.half_size > 0.0, v.forward, d); }
