// Transforms a mesh vertex to clip space; passes world position, normal,
// uv and tangent frame to the surface shader.
#version 450 core
layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in vec2 aUv;
layout(location = 3) in vec4 aTangent;

uniform mat4 uViewProj;
uniform mat4 uWorldFromObject;
uniform mat3 uNormalWorldFromObject;  // inverse transpose of the upper 3x3

out vec3 vWorldPos;
out vec3 vNormal;
out vec2 vUv;
out vec4 vTangent;

void main() {
    vec4 p = uWorldFromObject * vec4(aPosition, 1.0);
    vWorldPos = p.xyz;
    vNormal = uNormalWorldFromObject * aNormal;
    vUv = aUv;
    vTangent = vec4(mat3(uWorldFromObject) * aTangent.xyz, aTangent.w);
    gl_Position = uViewProj * p;
}
