#pragma once
// Private: the OpenGL declarations used inside simulator/render. libOSMesa (Debian 12, Mesa 22.3)
// exports the GL core entry points up to 4.x directly (checked with nm -D), so the prototypes from
// glext.h are linked against it; the few that it does not export (glClipControl) are looked up
// with OSMesaGetProcAddress.
#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/osmesa.h>
#include <GL/glext.h>
