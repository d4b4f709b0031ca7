// Reads a cube product at a list of world directions (for the orientation
// test and diagnostics): out[k] = envCube(uCube, dir[k]).
layout(local_size_x = 64) in;
layout(std430, binding = 0) readonly buffer Dirs { vec4 dirs[]; };
layout(std430, binding = 1) writeonly buffer Values { vec4 values[]; };
uniform samplerCube uCube;
uniform int uCount;

void main() {
    uint k = gl_GlobalInvocationID.x;
    if (k >= uint(uCount)) return;
    values[k] = vec4(envCubeLod(uCube, dirs[k].xyz, 0.0), 1.0);
}
