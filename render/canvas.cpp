#include "canvas.h"

#include <cmath>
#include <cstring>
#include <numbers>

#include "font.h"
#include "gl_context.h"
#include "gl.h"
#include "shader.h"

namespace impulse::render {

struct Canvas::Gl {
    // Smooth variants draw with analytic coverage; hard variants (NO_SMOOTH) serve None and Msaa4.
    Program disk_smooth{"disk.vert", "disk.frag"};
    Program disk_hard{"disk.vert", "disk.frag", "#define NO_SMOOTH 1"};
    Program segment_smooth{"segment.vert", "segment.frag"};
    Program segment_hard{"segment.vert", "segment.frag", "#define NO_SMOOTH 1"};
    Program text{"text.vert", "text.frag"};
    GLuint vao[3] = {}, vbo[3] = {};
    GLuint fbo = 0, colour = 0;             // single-sample target, read back
    GLuint fbo_ms = 0, colour_ms = 0;       // 4x multisampled target, resolved into fbo
    int fb_width = 0, fb_height = 0;
    bool fb_ms = false;

    Gl() {
        glGenVertexArrays(3, vao);
        glGenBuffers(3, vbo);
        // Disks: per instance (centre, radius+outline, fill, outline colour).
        glBindVertexArray(vao[0]);
        glBindBuffer(GL_ARRAY_BUFFER, vbo[0]);
        const GLsizei ds = sizeof(DiskInstance);
        instanced_float(0, 2, ds, offsetof(DiskInstance, cx));
        instanced_float(1, 2, ds, offsetof(DiskInstance, r));
        instanced_colour(2, ds, offsetof(DiskInstance, fill));
        instanced_colour(3, ds, offsetof(DiskInstance, edge_colour));
        // Segments: per instance (ends, half width + cap, colour).
        glBindVertexArray(vao[1]);
        glBindBuffer(GL_ARRAY_BUFFER, vbo[1]);
        const GLsizei ss = sizeof(SegmentInstance);
        instanced_float(0, 4, ss, offsetof(SegmentInstance, x0));
        instanced_float(1, 2, ss, offsetof(SegmentInstance, half_width));
        instanced_colour(2, ss, offsetof(SegmentInstance, colour));
        // Glyphs: plain triangles.
        glBindVertexArray(vao[2]);
        glBindBuffer(GL_ARRAY_BUFFER, vbo[2]);
        const GLsizei gs = sizeof(GlyphVertex);
        attribute_float(0, 2, gs, offsetof(GlyphVertex, x), 0);
        attribute_float(1, 2, gs, offsetof(GlyphVertex, u), 0);
        attribute_colour(2, gs, offsetof(GlyphVertex, colour), 0);
        glBindVertexArray(0);
        check_gl("setting up the canvas");
    }
    ~Gl() {
        release_framebuffers();
        glDeleteBuffers(3, vbo);
        glDeleteVertexArrays(3, vao);
    }
    static void attribute_float(GLuint loc, GLint n, GLsizei stride, std::size_t offset, GLuint divisor) {
        glEnableVertexAttribArray(loc);
        glVertexAttribPointer(loc, n, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(offset));
        glVertexAttribDivisor(loc, divisor);
    }
    static void attribute_colour(GLuint loc, GLsizei stride, std::size_t offset, GLuint divisor) {
        glEnableVertexAttribArray(loc);
        glVertexAttribPointer(loc, 4, GL_UNSIGNED_BYTE, GL_TRUE, stride, reinterpret_cast<const void*>(offset));
        glVertexAttribDivisor(loc, divisor);
    }
    static void instanced_float(GLuint loc, GLint n, GLsizei stride, std::size_t offset) {
        attribute_float(loc, n, stride, offset, 1);
    }
    static void instanced_colour(GLuint loc, GLsizei stride, std::size_t offset) {
        attribute_colour(loc, stride, offset, 1);
    }
    void release_framebuffers() {
        if (fbo) glDeleteFramebuffers(1, &fbo);
        if (colour) glDeleteRenderbuffers(1, &colour);
        if (fbo_ms) glDeleteFramebuffers(1, &fbo_ms);
        if (colour_ms) glDeleteRenderbuffers(1, &colour_ms);
        fbo = colour = fbo_ms = colour_ms = 0;
        fb_width = fb_height = 0;
    }
    void size_framebuffers(int w, int h, bool ms) {
        if (w == fb_width && h == fb_height && ms == fb_ms) return;
        release_framebuffers();
        GLint max = 0;
        glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max);
        if (w > max || h > max)
            throw RenderError("frame " + std::to_string(w) + "x" + std::to_string(h) +
                              " is larger than this OpenGL allows (" + std::to_string(max) + ")");
        make_target(fbo, colour, w, h, 0);
        if (ms) make_target(fbo_ms, colour_ms, w, h, 4);
        fb_width = w;
        fb_height = h;
        fb_ms = ms;
    }
    static void make_target(GLuint& fb, GLuint& rb, int w, int h, int samples) {
        glGenFramebuffers(1, &fb);
        glGenRenderbuffers(1, &rb);
        glBindRenderbuffer(GL_RENDERBUFFER, rb);
        if (samples > 0)
            glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, w, h);
        else
            glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
        glBindFramebuffer(GL_FRAMEBUFFER, fb);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb);
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
            throw RenderError("cannot make a " + std::to_string(w) + "x" + std::to_string(h) +
                              " framebuffer" + (samples ? " with multisampling" : ""));
    }
};

Canvas::Canvas() : gl_(std::make_unique<Gl>()) {}
Canvas::~Canvas() = default;

void Canvas::begin(int width, int height, Rgba background, Antialias aa) {
    if (width <= 0 || height <= 0)
        throw RenderError("frame size " + std::to_string(width) + "x" + std::to_string(height) + " is empty");
    width_ = width;
    height_ = height;
    background_ = background;
    aa_ = aa;
    for (std::size_t k = 0; k < used_; ++k) {
        layers_[k].disks.clear();
        layers_[k].segments.clear();
        layers_[k].glyphs.clear();
    }
    used_ = 0;
    layer();
}

void Canvas::layer() {
    if (used_ == layers_.size()) layers_.emplace_back();
    ++used_;
}

namespace {
void copy_colour(std::uint8_t* out, Rgba c) {
    out[0] = c.r;
    out[1] = c.g;
    out[2] = c.b;
    out[3] = c.a;
}
}  // namespace

void Canvas::disk(P2 c, float radius, Rgba fill, Rgba edge, float edge_width) {
    DiskInstance d{c.x, c.y, radius, edge_width, {}, {}};
    copy_colour(d.fill, fill);
    copy_colour(d.edge_colour, edge);
    current().disks.push_back(d);
}

void Canvas::segment(P2 a, P2 b, float width, Rgba colour, bool round_caps) {
    SegmentInstance s{a.x, a.y, b.x, b.y, 0.5f * width, round_caps ? 0.0f : 1.0f, {}};
    copy_colour(s.colour, colour);
    current().segments.push_back(s);
}

void Canvas::rect(float x0, float y0, float x1, float y1, Rgba colour) {
    const float ym = 0.5f * (y0 + y1);
    segment({x0, ym}, {x1, ym}, std::fabs(y1 - y0), colour, false);
}

float Canvas::text_width(const std::string& utf8, float size_px) {
    font();
    const int size = static_cast<int>(std::lround(size_px));
    const auto cps = decode_utf8(utf8);
    float w = 0;
    for (std::size_t k = 0; k < cps.size(); ++k) {
        if (k > 0) w += font_->kerning(cps[k - 1], cps[k], size);
        w += font_->glyph(cps[k], size).advance;
    }
    return w;
}

float Canvas::text(const std::string& utf8, P2 anchor, float size_px, Rgba colour, Align h, Align v,
                   float angle_deg) {
    return text(std::vector<TextSpan>{{utf8, size_px, 0}}, anchor, size_px, colour, h, v, angle_deg);
}

float Canvas::text_width(const std::vector<TextSpan>& spans) {
    float w = 0;
    for (const auto& s : spans) w += text_width(s.utf8, s.size_px);
    return w;
}

Font& Canvas::font() {
    if (!font_) font_ = std::make_unique<Font>();
    return *font_;
}

float Canvas::font_ascender(float size_px) { return font().ascender(static_cast<int>(std::lround(size_px))); }
float Canvas::font_descender(float size_px) { return font().descender(static_cast<int>(std::lround(size_px))); }
const std::string& Canvas::font_family() { return font().family(); }

float Canvas::text(const std::vector<TextSpan>& spans, P2 anchor, float size_px, Rgba colour, Align h, Align v,
                   float angle_deg) {
    const int main_size = static_cast<int>(std::lround(size_px));
    const float width = text_width(spans);
    const float asc = font().ascender(main_size), desc = font().descender(main_size);
    // Text-local frame: x along the baseline, y down; the anchor's offset from the pen origin.
    const float ox = h == Align::Start ? 0.0f : h == Align::Centre ? -0.5f * width : -width;
    const float oy = v == Align::Start ? asc : v == Align::Centre ? 0.5f * (asc - desc) : -desc;
    const float a = angle_deg * static_cast<float>(std::numbers::pi) / 180.0f;
    const float ca = std::cos(a), sa = std::sin(a);
    // Whole pixels for the anchor and pen keep FreeType's hinted coverage sharp.
    const float ax = std::round(anchor.x), ay = std::round(anchor.y);
    auto place = [&](float x, float y) {  // text-local -> pixels, rotated counter-clockwise
        return P2{ax + x * ca + y * sa, ay - x * sa + y * ca};
    };
    float pen = std::round(ox);
    std::uint8_t col[4];
    copy_colour(col, colour);
    auto& glyphs = current().glyphs;
    for (const auto& span : spans) {
        const int size = static_cast<int>(std::lround(span.size_px));
        const float base = std::round(oy) + std::round(span.rise_px);
        const auto cps = decode_utf8(span.utf8);
        for (std::size_t k = 0; k < cps.size(); ++k) {
            if (k > 0) pen += font_->kerning(cps[k - 1], cps[k], size);
            const Glyph& g = font_->glyph(cps[k], size);
            if (g.width > 0 && g.height > 0) {
                const float x0 = std::round(pen) + static_cast<float>(g.left);
                const float y0 = base - static_cast<float>(g.top);
                const float x1 = x0 + static_cast<float>(g.width), y1 = y0 + static_cast<float>(g.height);
                const P2 p00 = place(x0, y0), p10 = place(x1, y0), p01 = place(x0, y1), p11 = place(x1, y1);
                auto vertex = [&](P2 p, float u, float vv) {
                    GlyphVertex gv{p.x, p.y, u, vv, {col[0], col[1], col[2], col[3]}};
                    glyphs.push_back(gv);
                };
                vertex(p00, g.u0, g.v0);
                vertex(p10, g.u1, g.v0);
                vertex(p01, g.u0, g.v1);
                vertex(p10, g.u1, g.v0);
                vertex(p11, g.u1, g.v1);
                vertex(p01, g.u0, g.v1);
            }
            pen += g.advance;
        }
    }
    return width;
}

void Canvas::end(Image& out) {
    Gl& gl = *gl_;
    const bool ms = aa_ == Antialias::Msaa4;
    gl.size_framebuffers(width_, height_, ms);
    glBindFramebuffer(GL_FRAMEBUFFER, ms ? gl.fbo_ms : gl.fbo);
    // The edges are computed in the fragment shaders, not by the rasteriser, so multisampling only
    // helps if the shaders run once per sample (GL 4.0 sample shading; llvmpipe has it).
    if (ms) {
        glEnable(GL_SAMPLE_SHADING);
        glMinSampleShading(1.0f);
    }
    glViewport(0, 0, width_, height_);
    glClearColor(background_.r / 255.0f, background_.g / 255.0f, background_.b / 255.0f,
                 background_.a / 255.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    glEnable(GL_BLEND);
    // Straight alpha over the frame; the frame's own alpha accumulates as "over" too.
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    const bool smooth = aa_ == Antialias::Smooth;
    const Program& disk = smooth ? gl.disk_smooth : gl.disk_hard;
    const Program& seg = smooth ? gl.segment_smooth : gl.segment_hard;
    const float vw = static_cast<float>(width_), vh = static_cast<float>(height_);
    for (std::size_t k = 0; k < used_; ++k) {
        const Layer& l = layers_[k];
        if (!l.disks.empty()) {
            disk.use();
            glUniform2f(disk.uniform("u_viewport"), vw, vh);
            glBindVertexArray(gl.vao[0]);
            glBindBuffer(GL_ARRAY_BUFFER, gl.vbo[0]);
            glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(l.disks.size() * sizeof(DiskInstance)),
                         l.disks.data(), GL_STREAM_DRAW);
            glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(l.disks.size()));
        }
        if (!l.segments.empty()) {
            seg.use();
            glUniform2f(seg.uniform("u_viewport"), vw, vh);
            glBindVertexArray(gl.vao[1]);
            glBindBuffer(GL_ARRAY_BUFFER, gl.vbo[1]);
            glBufferData(GL_ARRAY_BUFFER,
                         static_cast<GLsizeiptr>(l.segments.size() * sizeof(SegmentInstance)),
                         l.segments.data(), GL_STREAM_DRAW);
            glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(l.segments.size()));
        }
        if (!l.glyphs.empty()) {
            gl.text.use();
            glUniform2f(gl.text.uniform("u_viewport"), vw, vh);
            glUniform1i(gl.text.uniform("u_atlas"), 0);
            glActiveTexture(GL_TEXTURE0);
            glBindTexture(GL_TEXTURE_2D, font_->texture());
            glBindVertexArray(gl.vao[2]);
            glBindBuffer(GL_ARRAY_BUFFER, gl.vbo[2]);
            glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(l.glyphs.size() * sizeof(GlyphVertex)),
                         l.glyphs.data(), GL_STREAM_DRAW);
            glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(l.glyphs.size()));
        }
    }
    glBindVertexArray(0);
    if (ms) {
        glDisable(GL_SAMPLE_SHADING);
        glBindFramebuffer(GL_READ_FRAMEBUFFER, gl.fbo_ms);
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, gl.fbo);
        glBlitFramebuffer(0, 0, width_, height_, 0, 0, width_, height_, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    }
    glBindFramebuffer(GL_READ_FRAMEBUFFER, gl.fbo);
    if (out.width != width_ || out.height != height_ ||
        out.rgba.size() != static_cast<std::size_t>(width_) * height_ * 4)  // a moved-from Image too
        out = Image(width_, height_);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    // Row 0 of the framebuffer is the image's top row (the shaders do not flip y), so the
    // read-back is already in Image order.
    glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, out.rgba.data());
    check_gl("drawing a frame");
}

}  // namespace impulse::render
