// chrome: the chrome map (filter.h, kernel chrome: the probe's lights blurred
// into soft blotches, plus the horizon gradient), read like a mirror.
//   Lo = tint * C(r),  r = 2 (n.v) n - v
uniform samplerCube uChrome;
uniform vec3 uTint;

vec3 shade(Surface s) {
    vec3 r = reflect(-s.V, s.N);
    return uTint * envCube(uChrome, r);
}
