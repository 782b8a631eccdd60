#pragma once
// The one place GL is included: core-profile prototypes straight from <GL/glcorearb.h>,
// resolved by glvnd's libOpenGL at link time (no loader; it dispatches to the current context
// whether EGL or GLX made it).

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <string>

namespace throng::render::gl {

// Compiles and links a vertex + fragment program; throws RenderError with the driver's log.
GLuint make_program(const char* name, const char* vertex_src, const char* fragment_src);
// Throws RenderError "what: GL error 0x..." when glGetError reports one (set-up paths only).
void check(const char* what);
// GL_RENDERER of the current context.
std::string renderer_string();

}  // namespace throng::render::gl
