// Shadow-map pass: the light-space distance of the nearest surface
// (lights.glsl): along the light's direction for a directional light, from
// the light for point and spot lights. The depth test keeps the nearest.
#version 450 core
in vec3 vWorldPos;
in vec3 vNormal;
uniform int uKind;  // 0 directional, else from the position
uniform vec3 uLightPos;
uniform vec3 uLightDir;
layout(location = 0) out float outT;

void main() { outT = uKind == 0 ? dot(vWorldPos, uLightDir) : length(vWorldPos - uLightPos); }
