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

// A light of irradiance E from l: the same normalised lobe at r,
//   Lo = tint E K(r.l): phong (e + 1) / (2 pi) max(0, c)^e, gauss
//   k / (2 pi (1 - exp(-2k))) exp(k (c - 1)), ggx W(l) / integral W
//   (W = D(h) / 4 max(0, r.l), h = normalize(r + l); shadows.h ggxLobeIntegral).
uniform int uKernel;        // 0 phong, 1 gauss, 2 ggx
uniform float uKernelParam; // exponent, sharpness, or alpha = p^2
uniform float uKernelNorm;  // the kernel's normalisation (see above)
vec3 direct(Surface s, vec3 l, vec3 E) {
    vec3 r = reflect(-s.V, s.N);
    float c = dot(r, l);
    float k;
    if (uKernel == 0) {
        k = uKernelNorm * pow(max(c, 0.0), uKernelParam);
    } else if (uKernel == 1) {
        k = uKernelNorm * exp(uKernelParam * (c - 1.0));
    } else {
        if (c <= 0.0) return vec3(0.0);
        vec3 h = normalize(r + l);
        float a2 = uKernelParam * uKernelParam;
        float nh = dot(r, h);
        float q = nh * nh * (a2 - 1.0) + 1.0;
        k = uKernelNorm * a2 / (3.14159265358979 * q * q) * 0.25 * c;
    }
    return uTint * E * k;
}
