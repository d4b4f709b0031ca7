// Lights besides the probe (scene "lights"; docs/render.md "Lights and
// shadows"). For light i at surface point P:
//   directional: l = -direction,       E = color intensity,            t = dot(P, direction)
//   point:       l = (pos - P) / d,    E = color intensity / d^2,      t = d
//   spot:        as point, E *= clamp((cos a - cos outer) / (cos inner - cos outer), 0, 1)^2,
//                cos a = dot(-l, direction) (glTF KHR_lights_punctual's cone)
// and the material's direct(s, l, E) gives Lo = f(l, v) E max(0, n.l).
//
// Shadow maps (shadow "map"): each texel holds the light-space distance t
// of the nearest surface the light sees there (shadow_depth_frag.glsl). A
// fragment at t_f is lit by a tap holding t_m when t_f - bias <= t_m, with
// the slope-scaled bias = w (1 + (1 + r) tan(theta)): w the world size of a
// texel at the fragment, theta the angle between n and l (tan capped at 10),
// r = (pcf - 1) / 2 the filter's radius in texels (its farthest tap lies
// r w away on a surface sloped by theta). Visibility is the mean over the
// pcf x pcf nearest taps around the fragment (percentage-closer filtering,
// Reeves, Salesin & Cook 1987). Outside a 2D map's square the light is not
// shadowed. Stencil-masked lights (shadow "planar" or "volume") come first,
// i < IBL_MASKED: their light goes to its own target and is added where the
// stencil test finds the pixel lit (renderer.cpp).
#ifdef IBL_LIGHTS
uniform int uLightType[IBL_LIGHTS];    // 0 directional, 1 point, 2 spot
uniform vec3 uLightPos[IBL_LIGHTS];
uniform vec3 uLightDir[IBL_LIGHTS];    // the direction the light travels (directional, spot)
uniform vec3 uLightE[IBL_LIGHTS];      // color * intensity
uniform vec2 uLightCone[IBL_LIGHTS];   // cos outer, 1 / (cos inner - cos outer)
uniform int uShadowKind[IBL_LIGHTS];   // 0 none (or stencil), 1 2D map, 2 cube map
uniform int uShadowSlot[IBL_LIGHTS];   // index into uShadow2D / uShadowCube
uniform mat4 uShadowClip[IBL_LIGHTS];  // world -> the 2D map's clip space
uniform vec3 uShadowParam[IBL_LIGHTS]; // texel size at unit distance (or absolute: ortho), pcf radius, map size
#if IBL_MAPS_2D > 0
uniform sampler2D uShadow2D[IBL_MAPS_2D];
#endif
#if IBL_MAPS_CUBE > 0
uniform samplerCube uShadowCube[IBL_MAPS_CUBE];
#endif

struct LightSample {
    vec3 l;   // unit direction towards the light
    vec3 E;   // irradiance on a surface facing it
    float t;  // light-space distance
};

LightSample lightAt(int i, vec3 P) {
    LightSample s;
    if (uLightType[i] == 0) {
        s.l = -uLightDir[i];
        s.E = uLightE[i];
        s.t = dot(P, uLightDir[i]);
        return s;
    }
    vec3 d = uLightPos[i] - P;
    float d2 = max(dot(d, d), 1e-20);
    s.t = sqrt(d2);
    s.l = d / s.t;
    s.E = uLightE[i] / d2;
    if (uLightType[i] == 2) {
        float k = clamp((dot(-s.l, uLightDir[i]) - uLightCone[i].x) * uLightCone[i].y, 0.0, 1.0);
        s.E *= k * k;
    }
    return s;
}

float shadowBias(int i, vec3 N, LightSample ls) {
    float w = uShadowParam[i].x * (uLightType[i] == 0 ? 1.0 : ls.t);
    float c = clamp(abs(dot(N, ls.l)), 1e-3, 1.0);
    float tanT = min(sqrt(1.0 - c * c) / c, 10.0);
    return w * (1.0 + (1.0 + uShadowParam[i].y) * tanT);
}

#if IBL_MAPS_2D > 0
float shadow2D(sampler2D map, int i, vec3 P, float bias, LightSample ls) {
    vec4 c = uShadowClip[i] * vec4(P, 1.0);
    if (c.w <= 0.0) return 1.0;
    vec2 uv = c.xy / c.w * 0.5 + 0.5;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) return 1.0;
    int n = int(uShadowParam[i].z), r = int(uShadowParam[i].y);
    ivec2 base = ivec2(floor(uv * float(n)));
    float lit = 0.0;
    for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
            float t = texelFetch(map, clamp(base + ivec2(dx, dy), ivec2(0), ivec2(n - 1)), 0).r;
            lit += ls.t - bias <= t ? 1.0 : 0.0;
        }
    return lit / float((2 * r + 1) * (2 * r + 1));
}
#endif

#if IBL_MAPS_CUBE > 0
// Taps: the direction from the light, offset by whole texels in the plane
// across it (one texel spans 2 / n at a face's centre), read nearest.
float shadowCube(samplerCube map, int i, vec3 P, float bias, LightSample ls) {
    vec3 d = -ls.l;
    vec3 a = normalize(cross(abs(d.y) < 0.9 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0), d));
    vec3 b = cross(d, a);
    float step = 2.0 / uShadowParam[i].z;
    int r = int(uShadowParam[i].y);
    float lit = 0.0;
    for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
            float t = textureLod(map, d + step * (float(dx) * a + float(dy) * b), 0.0).r;
            lit += ls.t - bias <= t ? 1.0 : 0.0;
        }
    return lit / float((2 * r + 1) * (2 * r + 1));
}
#endif

float shadowTerm(int i, vec3 P, vec3 N, LightSample ls) {
#if IBL_MAPS_2D > 0
    if (uShadowKind[i] == 1) return shadow2D(uShadow2D[uShadowSlot[i]], i, P, shadowBias(i, N, ls), ls);
#endif
#if IBL_MAPS_CUBE > 0
    if (uShadowKind[i] == 2) return shadowCube(uShadowCube[uShadowSlot[i]], i, P, shadowBias(i, N, ls), ls);
#endif
    return 1.0;
}

// Light i's contribution at the surface, shadow maps applied.
vec3 lightTerm(int i, Surface s) {
    LightSample ls = lightAt(i, s.P);
    if (ls.E == vec3(0.0)) return vec3(0.0);
    return direct(s, ls.l, ls.E) * shadowTerm(i, s.P, s.N, ls);
}
#endif
