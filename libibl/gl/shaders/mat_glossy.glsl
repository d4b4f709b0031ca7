// glossy: the blurred (prefiltered) environment map.
//   Lo = tint * K(r),  r = 2 (n.v) n - v
// K the probe convolved with the normalised lobe (CONVENTIONS.md
// "Integrals": Phong P_e, vMF G_k, or GGX S_p) by the library's filter.
uniform samplerCube uFiltered;
uniform vec3 uTint;

vec3 shade(Surface s) {
    vec3 r = reflect(-s.V, s.N);
    return uTint * envCube(uFiltered, r);
}
