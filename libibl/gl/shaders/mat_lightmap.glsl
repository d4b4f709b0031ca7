// diffuse with a light map (baked by `ibl lightmap`, the reference
// renderer's irradiance with occlusion, the probe's and the lights'):
//   Lo = albedo * E(uv1) / pi
// E read bilinearly from the map at the atlas coordinates uv1 (the map's
// gutters are dilated, so reads at a chart's rim see its own values).
uniform sampler2D uLightmap;
uniform vec3 uAlbedo;

vec3 shade(Surface s) { return uAlbedo * texture(uLightmap, s.uv1).rgb * (1.0 / 3.14159265358979); }

// The lights are in the map (with their shadows).
vec3 direct(Surface s, vec3 l, vec3 E) { return vec3(0.0); }
