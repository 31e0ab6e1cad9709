// An offscreen OpenGL context through OSMesa (Mesa's llvmpipe on the CPU): no display, no GPU.
// Core profile 3.3 is asked for, so the renderer uses only what every modern driver has; creation
// fails with a RenderError that says what was missing.
//
// A context is current on the thread that made it; each render thread creates its own.
#pragma once
#include <string>

namespace impulse::render {

class GlContext {
public:
    GlContext();  // throws RenderError
    ~GlContext();
    GlContext(const GlContext&) = delete;
    GlContext& operator=(const GlContext&) = delete;

    // Makes this context current on the calling thread.
    void make_current();
    std::string renderer() const;  // e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
    std::string version() const;   // e.g. "4.5 (Core Profile) Mesa 22.3.6"

private:
    void* context_ = nullptr;  // OSMesaContext
    unsigned char dummy_[16] = {};  // the default framebuffer; all drawing goes to framebuffer objects
};

// Throws RenderError naming `what` if GL has recorded an error.
void check_gl(const char* what);

}  // namespace impulse::render
