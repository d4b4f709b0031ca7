// diffuse, irradiance "map" (and SH of order > 2, baked by the library into
// a cube of E at texel centres):
//   Lo = albedo * E(n) / pi
// E from the library's irradiance cube, read at the normal.
uniform samplerCube uIrradiance;
uniform vec3 uAlbedo;

vec3 shade(Surface s) {
    return uAlbedo * envCube(uIrradiance, s.N) * (1.0 / 3.14159265358979);
}
