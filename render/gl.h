// The one place that includes the GL headers: core-profile prototypes, resolved by libOSMesa,
// which exports every GL entry point itself (no loader needed).
#pragma once
#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/glcorearb.h>
