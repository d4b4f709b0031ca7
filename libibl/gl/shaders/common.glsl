// Shared by every surface and background shader: how the front end reads
// the library's products. Nothing here computes a map; these are lookups.
//
// Directions: world directions w (CONVENTIONS.md, +Y up) are turned into the
// probe's file directions by uFileFromWorld (the products are in file
// directions: the scene's rotate / convention are applied here, exactly, with
// no resampling). Cube products are uploaded with our +Z and -Z faces swapped
// and read at w * (1, 1, -1): GL's cube table (RenderMan, left-handed) then
// picks our face and texel (CONVENTIONS.md "cube"; pinned by the test
// GlCube.SamplesLikeTheLibrary).
#version 450 core

uniform mat3 uFileFromWorld;
uniform float uProbeScale;  // 2^exposure of the scene's probe

vec3 glCubeDirection(vec3 wFile) { return wFile * vec3(1.0, 1.0, -1.0); }

vec3 envCube(samplerCube map, vec3 wWorld) {
    return uProbeScale * texture(map, glCubeDirection(uFileFromWorld * wWorld)).rgb;
}

vec3 envCubeLod(samplerCube map, vec3 wWorld, float lod) {
    return uProbeScale * textureLod(map, glCubeDirection(uFileFromWorld * wWorld), lod).rgb;
}

// What a material's shade() receives, in world space.
struct Surface {
    vec3 P;    // position
    vec3 N;    // unit shading normal (facing the viewer's side)
    vec3 V;    // unit direction towards the viewer
    vec2 uv;   // TEXCOORD_0 (glTF, v down)
    vec2 uv1;  // light-map atlas coordinates (IBL_LIGHTMAP; 0 otherwise)
    vec3 T;    // unit tangent (0 when the mesh has none)
    vec3 B;    // unit bitangent
};
