// E(n) from the library's shader form of the SH irradiance (sh.h
// shToShader, irradiance = true, A_l folded in), n in file directions:
//   E = s0 + s1 y + s2 z + s3 x + s4 x y + s5 y z + s6 z^2 + s7 x z + s8 (x^2 - y^2)
uniform vec3 uSh[9];

vec3 shIrradiance(vec3 nWorld) {
    vec3 n = uFileFromWorld * nWorld;
    return uProbeScale * (uSh[0] + uSh[1] * n.y + uSh[2] * n.z + uSh[3] * n.x + uSh[4] * (n.x * n.y) +
                          uSh[5] * (n.y * n.z) + uSh[6] * (n.z * n.z) + uSh[7] * (n.x * n.z) +
                          uSh[8] * (n.x * n.x - n.y * n.y));
}
