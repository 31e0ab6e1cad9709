#include "font.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <cstdlib>
#include <filesystem>

#include "gl.h"
#include "image.h"

namespace impulse::render {

namespace {
FT_Face face_of(void* f) { return static_cast<FT_Face>(f); }
}  // namespace

Font::Font() {
    std::vector<std::string> candidates;
    if (const char* env = std::getenv("IMPULSE_FONT"); env && *env) candidates.emplace_back(env);
    candidates.emplace_back("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf");
    FT_Library lib = nullptr;
    if (FT_Init_FreeType(&lib) != 0) throw RenderError("cannot initialise FreeType");
    library_ = lib;
    std::string tried;
    for (const auto& c : candidates) {
        FT_Face face = nullptr;
        if (std::filesystem::exists(c) && FT_New_Face(lib, c.c_str(), 0, &face) == 0) {
            face_ = face;
            path_ = c;
            family_ = face->family_name ? face->family_name : "sans-serif";
            break;
        }
        tried += (tried.empty() ? "" : ", ") + c;
    }
    if (!face_) {
        FT_Done_FreeType(lib);
        throw RenderError("no font for plot labels (tried " + tried +
                          "; install fonts-dejavu-core or set IMPULSE_FONT to a .ttf file)");
    }
    glGenTextures(1, &texture_);
    glBindTexture(GL_TEXTURE_2D, texture_);
    std::vector<std::uint8_t> zero(static_cast<std::size_t>(kAtlas) * kAtlas, 0);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, kAtlas, kAtlas, 0, GL_RED, GL_UNSIGNED_BYTE, zero.data());
    // Glyph quads are placed on whole pixels at their rasterised size: nearest sampling keeps
    // FreeType's antialiasing exactly as rendered.
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
}

Font::~Font() {
    if (texture_) glDeleteTextures(1, &texture_);
    if (face_) FT_Done_Face(face_of(face_));
    if (library_) FT_Done_FreeType(static_cast<FT_Library>(library_));
}

void Font::set_size(int size_px) {
    if (size_ == size_px) return;
    FT_Set_Pixel_Sizes(face_of(face_), 0, static_cast<FT_UInt>(size_px));
    size_ = size_px;
}

float Font::ascender(int size_px) {
    set_size(size_px);
    return static_cast<float>(face_of(face_)->size->metrics.ascender) / 64.0f;
}

float Font::descender(int size_px) {
    set_size(size_px);
    return -static_cast<float>(face_of(face_)->size->metrics.descender) / 64.0f;
}

float Font::kerning(std::uint32_t left, std::uint32_t right, int size_px) {
    FT_Face f = face_of(face_);
    if (!FT_HAS_KERNING(f)) return 0;
    set_size(size_px);
    FT_Vector k{};
    FT_Get_Kerning(f, FT_Get_Char_Index(f, left), FT_Get_Char_Index(f, right), FT_KERNING_DEFAULT, &k);
    return static_cast<float>(k.x) / 64.0f;
}

const Glyph& Font::glyph(std::uint32_t codepoint, int size_px) {
    const auto key = std::make_pair(codepoint, size_px);
    if (auto it = glyphs_.find(key); it != glyphs_.end()) return it->second;
    set_size(size_px);
    FT_Face f = face_of(face_);
    FT_UInt index = FT_Get_Char_Index(f, codepoint);
    if (index == 0) index = FT_Get_Char_Index(f, '?');  // a visible stand-in, not a blank
    if (FT_Load_Glyph(f, index, FT_LOAD_DEFAULT) != 0 || FT_Render_Glyph(f->glyph, FT_RENDER_MODE_NORMAL) != 0)
        throw RenderError("FreeType cannot render code point " + std::to_string(codepoint));
    const FT_Bitmap& bm = f->glyph->bitmap;
    const int w = static_cast<int>(bm.width), h = static_cast<int>(bm.rows);
    if (shelf_x_ + w + 1 > kAtlas) {
        shelf_x_ = 0;
        shelf_y_ += shelf_h_ + 1;
        shelf_h_ = 0;
    }
    if (shelf_y_ + h + 1 > kAtlas) throw RenderError("glyph atlas full (too many text sizes)");
    if (w > 0 && h > 0) {
        glBindTexture(GL_TEXTURE_2D, texture_);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glPixelStorei(GL_UNPACK_ROW_LENGTH, bm.pitch);
        glTexSubImage2D(GL_TEXTURE_2D, 0, shelf_x_, shelf_y_, w, h, GL_RED, GL_UNSIGNED_BYTE, bm.buffer);
        glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
    }
    const float s = 1.0f / kAtlas;
    Glyph g{static_cast<float>(shelf_x_) * s, static_cast<float>(shelf_y_) * s,
            static_cast<float>(shelf_x_ + w) * s, static_cast<float>(shelf_y_ + h) * s,
            w, h, f->glyph->bitmap_left, f->glyph->bitmap_top,
            static_cast<float>(f->glyph->advance.x) / 64.0f};
    shelf_x_ += w + 1;
    shelf_h_ = std::max(shelf_h_, h);
    return glyphs_.emplace(key, g).first->second;
}

std::vector<std::uint32_t> decode_utf8(const std::string& s) {
    std::vector<std::uint32_t> out;
    for (std::size_t i = 0; i < s.size();) {
        const auto c = static_cast<unsigned char>(s[i]);
        const int n = c < 0x80 ? 0 : (c >> 5) == 6 ? 1 : (c >> 4) == 14 ? 2 : (c >> 3) == 30 ? 3 : -1;
        if (n < 0) {
            out.push_back(0xFFFD);
            ++i;
            continue;
        }
        std::uint32_t cp = n == 0 ? c : (c & (0x3Fu >> n));
        bool ok = true;
        for (int k = 1; k <= n; ++k) {
            if (i + k >= s.size() || (static_cast<unsigned char>(s[i + k]) & 0xC0) != 0x80) {
                ok = false;
                break;
            }
            cp = (cp << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3Fu);
        }
        if (!ok) {
            out.push_back(0xFFFD);
            ++i;
            continue;
        }
        out.push_back(cp);
        i += static_cast<std::size_t>(n) + 1;
    }
    return out;
}

}  // namespace impulse::render
