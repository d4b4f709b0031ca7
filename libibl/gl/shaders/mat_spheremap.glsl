// spheremap: the sphere environment map (GL_SPHERE_MAP).
//   r_e = eye-space reflection of the eye-space view ray,
//   m = 2 sqrt(r_e.x^2 + r_e.y^2 + (r_e.z + 1)^2),  (s, t) = r_e.xy / m + 1/2,
//   Lo = tint * M(s, 1 - t)
// M: the mirror-ball map the library made for this camera (CONVENTIONS.md
// sphere layout with file direction = diag(-1, 1, -1) * eye direction, so
// its (u, v) are exactly GL's (s, 1 - t); the image is stored top row
// first). Exact where r_e is near +Z (the view reflected back), increasingly
// stretched towards the rim, singular at r_e = -Z (straight away from the
// camera), which maps to the whole rim; and only right for this view.
uniform sampler2D uSphereMap;
uniform mat3 uEyeFromWorld;
uniform vec3 uTint;

vec3 shade(Surface s) {
    vec3 r = uEyeFromWorld * reflect(-s.V, s.N);
    float m = 2.0 * sqrt(r.x * r.x + r.y * r.y + (r.z + 1.0) * (r.z + 1.0));
    vec2 st = r.xy / max(m, 1e-12) + 0.5;
    return uTint * uProbeScale * texture(uSphereMap, vec2(st.x, 1.0 - st.y)).rgb;
}

// No direct term: a point light's reflection in a mirror (a delta BRDF) has no area.
vec3 direct(Surface s, vec3 l, vec3 E) { return vec3(0.0); }
