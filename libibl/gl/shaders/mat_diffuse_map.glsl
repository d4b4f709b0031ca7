// diffuse, irradiance "map" (and SH of order > 2, baked by the library into
// a cube of E at texel centres):
//   Lo = albedo * E(n) / pi
// E from the library's irradiance cube, read at the normal.
uniform samplerCube uIrradiance;
uniform vec3 uAlbedo;

vec3 shade(Surface s) {
    return uAlbedo * envCube(uIrradiance, s.N) * (1.0 / 3.14159265358979);
}

// A light: Lambert, Lo = albedo / pi E max(0, n.l).
vec3 direct(Surface s, vec3 l, vec3 E) { return uAlbedo * E * (max(dot(s.N, l), 0.0) / 3.14159265358979); }
