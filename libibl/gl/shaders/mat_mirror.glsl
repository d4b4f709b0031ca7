// mirror: the cube environment map.
//   Lo = tint * L(r),  r = 2 (n.v) n - v
// L from the radiance cube (the probe converted by the library), bilinear,
// seamless across faces.
uniform samplerCube uRadiance;
uniform vec3 uTint;

vec3 shade(Surface s) {
    vec3 r = reflect(-s.V, s.N);
    return uTint * envCube(uRadiance, r);
}

// No direct term: a point light's reflection in a mirror (a delta BRDF) has no area.
vec3 direct(Surface s, vec3 l, vec3 E) { return vec3(0.0); }
