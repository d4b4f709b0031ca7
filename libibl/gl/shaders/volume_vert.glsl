// Shadow volumes and planar shadows: world-space homogeneous points (w = 0
// at infinity, drawn with depth clamping) to clip space. Planar shadows
// project the caster's points onto the receiver (uWorldFromObject includes
// the projection) and clip what is not between the light and the plane
// (two clip distances, shadows.h planarClip).
#version 450 core
layout(location = 0) in vec4 aPoint;
uniform mat4 uViewProj;
uniform mat4 uWorldFromObject;   // planar: the projection times the caster's placement
uniform mat4 uCasterWorld;       // planar: the caster's placement alone (for the clip distances)
uniform vec4 uClip0, uClip1;     // planar clip planes on the caster's world points; (0,0,0,1) = off
out float gl_ClipDistance[2];
void main() {
    vec4 w = uCasterWorld * aPoint;
    gl_ClipDistance[0] = dot(uClip0, w);
    gl_ClipDistance[1] = dot(uClip1, w);
    gl_Position = uViewProj * (uWorldFromObject * aPoint);
}
