#include "gl_context.h"

#include <GL/osmesa.h>

#include <string>

#include "gl.h"
#include "image.h"

namespace impulse::render {

GlContext::GlContext() {
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_STENCIL_BITS, 0,
                           OSMESA_PROFILE, OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 3,
                           OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
    OSMesaContext c = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!c)
        throw RenderError(
            "cannot create an OpenGL 3.3 core-profile context through OSMesa (is libosmesa6 "
            "installed, and is it Mesa 12 or newer?)");
    context_ = c;
    make_current();
}

GlContext::~GlContext() {
    if (context_) OSMesaDestroyContext(static_cast<OSMesaContext>(context_));
}

void GlContext::make_current() {
    if (!OSMesaMakeCurrent(static_cast<OSMesaContext>(context_), dummy_, GL_UNSIGNED_BYTE, 2, 2))
        throw RenderError("OSMesaMakeCurrent failed");
}

std::string GlContext::renderer() const {
    const auto* s = glGetString(GL_RENDERER);
    return s ? reinterpret_cast<const char*>(s) : "?";
}

std::string GlContext::version() const {
    const auto* s = glGetString(GL_VERSION);
    return s ? reinterpret_cast<const char*>(s) : "?";
}

void check_gl(const char* what) {
    const GLenum e = glGetError();
    if (e != GL_NO_ERROR) throw RenderError(std::string("OpenGL error ") + std::to_string(e) + " in " + what);
}

}  // namespace impulse::render
