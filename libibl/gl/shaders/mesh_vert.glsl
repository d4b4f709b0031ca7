// Transforms a mesh vertex to clip space; passes world position, normal,
// and (when the material reads textures: IBL_UV, IBL_TANGENT) uv and
// tangent to the surface shader. Every varying costs llvmpipe setup per
// triangle and interpolation per fragment, so unused ones are left out.
#version 450 core
layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in vec2 aUv;
layout(location = 3) in vec4 aTangent;
layout(location = 4) in vec2 aUv1;

uniform mat4 uViewProj;
uniform mat4 uWorldFromObject;
uniform mat3 uNormalWorldFromObject;  // inverse transpose of the upper 3x3

invariant gl_Position;  // the same depth in every program: stencil passes redraw receivers with GL_LEQUAL
out vec3 vWorldPos;
out vec3 vNormal;
#ifdef IBL_UV
out vec2 vUv;
#endif
#ifdef IBL_TANGENT
out vec4 vTangent;
#endif
#ifdef IBL_LIGHTMAP
out vec2 vUv1;
#endif

void main() {
    vec4 p = uWorldFromObject * vec4(aPosition, 1.0);
    vWorldPos = p.xyz;
    vNormal = uNormalWorldFromObject * aNormal;
#ifdef IBL_UV
    vUv = aUv;
#endif
#ifdef IBL_TANGENT
    vTangent = vec4(mat3(uWorldFromObject) * aTangent.xyz, aTangent.w);
#endif
#ifdef IBL_LIGHTMAP
    vUv1 = aUv1;
#endif
    gl_Position = uViewProj * p;
}
