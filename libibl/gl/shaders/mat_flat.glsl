// flat: unlit, Lo = color (the raster baseline of the benchmarks).
uniform vec3 uColor;

vec3 shade(Surface s) { return uColor; }

// Unlit: no direct term either.
vec3 direct(Surface s, vec3 l, vec3 E) { return vec3(0.0); }
