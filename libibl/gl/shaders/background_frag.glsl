// The background: the probe (or its GGX-blurred version) seen through the
// camera, L(d) with d the world direction of the fragment's camera ray.
uniform samplerCube uBackground;
uniform mat4 uWorldFromClip;  // inverse of uViewProj
uniform vec3 uCameraPos;
uniform vec2 uViewport;       // render target size in pixels

layout(location = 0) out vec4 outColor;
layout(location = 1) out vec4 outNormalMask;
layout(location = 2) out vec4 outDepth;

void main() {
    vec2 ndc = gl_FragCoord.xy / uViewport * 2.0 - 1.0;
    vec4 far = uWorldFromClip * vec4(ndc, 1.0, 1.0);
    vec3 d = normalize(far.xyz / far.w - uCameraPos);
    outColor = vec4(envCube(uBackground, d), 1.0);
    outNormalMask = vec4(0.0);
    outDepth = vec4(0.0);
}
