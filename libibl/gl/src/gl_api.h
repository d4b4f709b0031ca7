// Private: the GL API through OSMesa (no loader: Mesa exports every entry
// point; see ../shared/PLATFORM.md).
#pragma once
#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>
