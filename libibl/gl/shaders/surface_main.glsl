// The surface shader's main: builds the Surface of the fragment and calls
// the material's shade() (the material's file comes before this one).
//
// Analytic spheres: where the mesh is the tessellated hull of an exact
// sphere (mesh.h analyticSphere), the view ray is intersected with the sphere
// itself (|o + t d - c|^2 = r^2, the near root; written with
// h = r^2 - |oc - (oc.d) d|^2 to avoid cancellation), fragments whose ray
// misses are discarded and the depth of the exact hit is written, so a
// mirror sphere shows the exact reflection, not its facets. Only the program
// variant compiled with IBL_ANALYTIC_SPHERE writes gl_FragDepth: a shader that
// writes it disables the early depth test (every hidden fragment is shaded).
in vec3 vWorldPos;
in vec3 vNormal;
#ifdef IBL_UV
in vec2 vUv;
#endif
#ifdef IBL_TANGENT
in vec4 vTangent;
#endif
#ifdef IBL_LIGHTMAP
in vec2 vUv1;
#endif

uniform mat4 uViewProj;
uniform vec3 uCameraPos;
uniform vec4 uSphere;  // world centre, radius (IBL_ANALYTIC_SPHERE)
uniform bool uFarHit;  // the far root (a transparent sphere's back-face pass)
uniform mat4 uView;

uniform float uOpacity;  // the material's opacity k (1 for opaque objects)

// Outputs. Opaque objects: colour (alpha 1), the AOVs, and the light of each
// stencil-masked light (lights.glsl). Sorted transparent objects: colour with
// alpha k, blended SRC_ALPHA, ONE_MINUS_SRC_ALPHA: C = k C_object + (1 - k) C_behind.
// Order-independent (IBL_OIT): the weighted sums of oit_composite_frag.glsl,
// with McGuire & Bavoil's depth weight (their eq. 10):
//   w = k clamp(10 / (1e-5 + (z / 5)^2 + (z / 200)^6), 1e-2, 3e3), z the view depth.
layout(location = 0) out vec4 outColor;
#ifdef IBL_OIT
layout(location = 1) out vec4 outReveal;
#else
layout(location = 1) out vec4 outNormalMask;  // world normal, coverage 1
layout(location = 2) out vec4 outDepth;       // view-space depth (distance along the view axis)
#endif
#if defined(IBL_LIGHTS) && IBL_MASKED > 0
layout(location = 3) out vec4 outMasked[IBL_MASKED];
#endif

void main() {
    Surface s;
    s.P = vWorldPos;
    s.N = normalize(vNormal);
#ifdef IBL_ANALYTIC_SPHERE
    {
        vec3 d = normalize(vWorldPos - uCameraPos);
        vec3 oc = uCameraPos - uSphere.xyz;
        float b = dot(oc, d);
        vec3 q = oc - b * d;
        float h = uSphere.w * uSphere.w - dot(q, q);
        if (h < 0.0) discard;
        float t = uFarHit ? -b + sqrt(h) : -b - sqrt(h);
        if (t < 0.0) t = -b + sqrt(h);  // the camera inside the sphere: its far side
        if (t < 0.0) discard;           // the sphere behind the camera
        s.P = uCameraPos + t * d;
        s.N = normalize(s.P - uSphere.xyz);
        if (dot(s.N, d) > 0.0) s.N = -s.N;  // seen from inside
        vec4 clip = uViewProj * vec4(s.P, 1.0);
        gl_FragDepth = clamp(0.5 * clip.z / clip.w + 0.5, 0.0, 1.0);
    }
#else
    if (!gl_FrontFacing) s.N = -s.N;
#endif
    s.V = normalize(uCameraPos - s.P);
#ifdef IBL_UV
    s.uv = vUv;
#else
    s.uv = vec2(0.0);
#endif
#ifdef IBL_LIGHTMAP
    s.uv1 = vUv1;
#else
    s.uv1 = vec2(0.0);
#endif
#ifdef IBL_TANGENT
    vec3 t = vTangent.xyz - s.N * dot(s.N, vTangent.xyz);
    float tl = length(t);
    s.T = tl > 1e-8 ? t / tl : vec3(0.0);
    s.B = (vTangent.w < 0.0 ? -1.0 : 1.0) * cross(s.N, s.T);
#else
    s.T = vec3(0.0);
    s.B = vec3(0.0);
#endif
    vec3 c = shade(s);
#ifdef IBL_LIGHTS
#if IBL_MASKED > 0
    for (int i = 0; i < IBL_MASKED; ++i) outMasked[i] = vec4(lightTerm(i, s), 1.0);
#endif
    for (int i = IBL_MASKED; i < IBL_LIGHTS; ++i) c += lightTerm(i, s);
#endif
    float z = -(uView * vec4(s.P, 1.0)).z;
#ifdef IBL_OIT
    float zw = clamp(10.0 / (1e-5 + pow(z / 5.0, 2.0) + pow(z / 200.0, 6.0)), 1e-2, 3e3);
    float w = uOpacity * zw;  // the paper's w(z, k), which holds k once more
    outColor = vec4(c * uOpacity * w, uOpacity * w);
    outReveal = vec4(uOpacity);
#else
    outColor = vec4(c, uOpacity);
    outNormalMask = vec4(s.N, 1.0);
    outDepth = vec4(z, 0.0, 0.0, 1.0);
#endif
}
