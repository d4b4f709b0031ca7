// Adds a stencil-masked light's contribution (its own target, written by
// the objects pass) where the stencil test finds the pixel lit; alpha is
// left as it is (blend ONE, ONE with alpha 0).
#version 450 core
uniform sampler2D uLight;
layout(location = 0) out vec4 outColor;
void main() { outColor = vec4(texelFetch(uLight, ivec2(gl_FragCoord.xy), 0).rgb, 0.0); }
