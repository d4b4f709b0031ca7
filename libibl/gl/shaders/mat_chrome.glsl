// chrome: the chrome map (filter.h, kernel chrome: the probe's lights blurred
// into soft blotches, plus the horizon gradient), read like a mirror.
//   Lo = tint * C(r),  r = 2 (n.v) n - v
uniform samplerCube uChrome;
uniform vec3 uTint;

vec3 shade(Surface s) {
    vec3 r = reflect(-s.V, s.N);
    return uTint * envCube(uChrome, r);
}

// No direct term: a point light's reflection in a mirror (a delta BRDF) has no area.
vec3 direct(Surface s, vec3 l, vec3 E) { return vec3(0.0); }
