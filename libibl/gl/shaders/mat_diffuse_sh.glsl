// diffuse, irradiance "sh" of order <= 2:
//   Lo = albedo * E(n) / pi,  E from sh_irradiance.glsl (the library's SH)
uniform vec3 uAlbedo;

vec3 shade(Surface s) {
    return uAlbedo * shIrradiance(s.N) * (1.0 / 3.14159265358979);
}

// A light: Lambert, Lo = albedo / pi E max(0, n.l).
vec3 direct(Surface s, vec3 l, vec3 E) { return uAlbedo * E * (max(dot(s.N, l), 0.0) / 3.14159265358979); }
