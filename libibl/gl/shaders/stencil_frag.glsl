// Stencil-only passes (receiver marks, projected planar shadows, shadow
// volumes): no colour is written (the colour mask is off); the optional
// colour is the shadow volumes' wireframe.
#version 450 core
uniform vec4 uColor;
layout(location = 0) out vec4 outColor;
void main() { outColor = uColor; }
