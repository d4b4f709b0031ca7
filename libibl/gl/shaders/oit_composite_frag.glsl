// Weighted blended order-independent transparency (McGuire & Bavoil 2013,
// JCGT 2(2)): the transparent pass accumulated A = sum(w_i k_i C_i, w_i k_i)
// and R = prod(1 - k_i); the pixel becomes
//   C = (A.rgb / A.a) (1 - R) + C_behind R
// (blend SRC_ALPHA, ONE_MINUS_SRC_ALPHA with alpha 1 - R). Exact for one
// layer; for several the weights w_i (depth-based, oit in surface_main.glsl)
// stand in for the order.
#version 450 core
uniform sampler2D uAccum;
uniform sampler2D uReveal;
layout(location = 0) out vec4 outColor;
void main() {
    ivec2 q = ivec2(gl_FragCoord.xy);
    vec4 a = texelFetch(uAccum, q, 0);
    float r = texelFetch(uReveal, q, 0).r;
    if (r >= 1.0) discard;
    outColor = vec4(a.rgb / max(a.a, 1e-30), 1.0 - r);
}
