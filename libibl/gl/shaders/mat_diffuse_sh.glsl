// diffuse, irradiance "sh" of order <= 2:
//   Lo = albedo * E(n) / pi,  E from sh_irradiance.glsl (the library's SH)
uniform vec3 uAlbedo;

vec3 shade(Surface s) {
    return uAlbedo * shIrradiance(s.N) * (1.0 / 3.14159265358979);
}
