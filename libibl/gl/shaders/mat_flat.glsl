// flat: unlit, Lo = color (the raster baseline of the benchmarks).
uniform vec3 uColor;

vec3 shade(Surface s) { return uColor; }
