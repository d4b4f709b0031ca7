// The pixel: the box average of its S x S supersamples (image.samples per
// axis, on a regular grid), i.e. the box filter of the scene file's pixel
// definition. Normals are averaged over covered samples, depth over
// covered samples (0 where none), the mask is the covered fraction.
#version 450 core
uniform sampler2D uColor;
uniform sampler2D uNormalMask;
uniform sampler2D uDepth;
uniform int uSamples;
uniform bool uAovs;

layout(location = 0) out vec4 outColor;
layout(location = 1) out vec4 outNormalMask;
layout(location = 2) out vec4 outDepth;

void main() {
    ivec2 base = ivec2(gl_FragCoord.xy) * uSamples;
    vec4 c = vec4(0.0), nm = vec4(0.0);
    float z = 0.0;
    for (int j = 0; j < uSamples; ++j)
        for (int i = 0; i < uSamples; ++i) {
            c += texelFetch(uColor, base + ivec2(i, j), 0);
            if (uAovs) {
                nm += texelFetch(uNormalMask, base + ivec2(i, j), 0);
                z += texelFetch(uDepth, base + ivec2(i, j), 0).r;
            }
        }
    float n = float(uSamples * uSamples);
    outColor = c / n;
    outNormalMask = vec4(nm.w > 0.0 ? nm.xyz / nm.w : vec3(0.0), nm.w / n);
    outDepth = vec4(nm.w > 0.0 ? z / nm.w : 0.0, 0.0, 0.0, 1.0);
}
