// Text for plot labels through FreeType (Debian's libfreetype), from a Debian font (DejaVu Sans,
// fonts-dejavu-core): real hinting, kerning and antialiasing that hand-drawn glyphs would not
// have. Glyphs are rasterised on first use into one 8-bit atlas texture.
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace impulse::render {

struct Glyph {
    float u0, v0, u1, v1;  // atlas rectangle, normalised
    int width, height;     // bitmap size, pixels
    int left, top;         // bearing: bitmap origin relative to the pen on the baseline (top is up)
    float advance;         // pixels
};

class Font {
public:
    // Looks for $IMPULSE_FONT, then DejaVu Sans in Debian's location; throws RenderError naming
    // the paths tried.
    Font();
    ~Font();
    Font(const Font&) = delete;
    Font& operator=(const Font&) = delete;

    const Glyph& glyph(std::uint32_t codepoint, int size_px);
    float kerning(std::uint32_t left, std::uint32_t right, int size_px);
    float ascender(int size_px);   // pixels above the baseline
    float descender(int size_px);  // pixels below the baseline (positive)
    unsigned texture() const { return texture_; }
    const std::string& path() const { return path_; }
    // The face's family name ("DejaVu Sans"): what an SVG names for the same text.
    const std::string& family() const { return family_; }

private:
    void set_size(int size_px);
    void* library_ = nullptr;  // FT_Library
    void* face_ = nullptr;     // FT_Face
    std::string path_;
    std::string family_;
    int size_ = 0;
    unsigned texture_ = 0;
    static constexpr int kAtlas = 1024;
    int shelf_x_ = 0, shelf_y_ = 0, shelf_h_ = 0;
    std::map<std::pair<std::uint32_t, int>, Glyph> glyphs_;
};

// UTF-8 to code points; malformed bytes become U+FFFD.
std::vector<std::uint32_t> decode_utf8(const std::string& s);

}  // namespace impulse::render
