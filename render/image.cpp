#include "image.h"

#include <png.h>

#include <algorithm>
#include <bit>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>

namespace impulse::render {

namespace {

struct FileCloser {
    void operator()(std::FILE* f) const {
        if (f) std::fclose(f);
    }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

// libpng reports errors through a callback that must not return. It throws: Debian builds C code
// with unwind tables (gcc's default on amd64 and arm64), so the exception passes libpng's frames,
// and the guards below free the png structs. (setjmp/longjmp would skip C++ destructors.)
[[noreturn]] void png_throw(png_structp png, png_const_charp msg) {
    const auto* where = static_cast<const std::string*>(png_get_error_ptr(png));
    throw RenderError("PNG " + (where ? *where : std::string("?")) + ": " + msg);
}
void png_quiet(png_structp, png_const_charp) {}

// Whether every pixel's alpha is 255: eight bytes (two pixels) at a time, so it costs ~0.1 ms
// a frame against the milliseconds zlib spends on the fourth byte (gcc -O2 does not vectorise
// the byte loop).
bool opaque(const Image& image) {
    // Bytes 3 and 7 of the word, wherever the machine's byte order puts them.
    constexpr std::uint64_t kAlpha =
        std::endian::native == std::endian::little ? 0xFF000000FF000000ull : 0x000000FF000000FFull;
    const std::uint8_t* p = image.rgba.data();
    const std::size_t words = image.rgba.size() / 8;
    std::uint64_t all = ~0ull;
    for (std::size_t k = 0; k < words; ++k) {
        std::uint64_t w;
        std::memcpy(&w, p + 8 * k, 8);
        all &= w;
    }
    if ((all & kAlpha) != kAlpha) return false;
    return image.rgba.size() % 8 == 0 || image.rgba.back() == 255;  // an odd pixel count's last
}

// One PNG being written (to a file or to memory): the libpng structs, freed however it ends, and
// the RGBA rows of an image. `where` names it in libpng's errors and must outlive the writer.
class PngWriter {
public:
    explicit PngWriter(const std::string& where) {
        png_ = png_create_write_struct(PNG_LIBPNG_VER_STRING, const_cast<std::string*>(&where), png_throw, png_quiet);
        info_ = png_ ? png_create_info_struct(png_) : nullptr;
        if (!info_) {
            png_destroy_write_struct(&png_, &info_);
            throw RenderError("out of memory writing the PNG " + where);
        }
    }
    ~PngWriter() { png_destroy_write_struct(&png_, &info_); }
    PngWriter(const PngWriter&) = delete;
    PngWriter& operator=(const PngWriter&) = delete;
    png_structp png() const { return png_; }
    void write(const Image& image, const PngOptions& opt) {
        png_set_compression_level(png_, opt.compression);
        if (opt.strategy >= 0) png_set_compression_strategy(png_, opt.strategy);
        const int filters[] = {PNG_FILTER_NONE, PNG_FILTER_SUB, PNG_FILTER_UP, PNG_FILTER_PAETH, PNG_ALL_FILTERS};
        png_set_filter(png_, PNG_FILTER_TYPE_BASE, filters[static_cast<int>(opt.filter)]);
        // Opaque images lose nothing as RGB; libpng drops the fourth byte of each pixel itself
        // (png_set_filler on a write strips it), so the rows are passed as they are.
        const bool rgb = opt.rgb_when_opaque && opaque(image);
        png_set_IHDR(png_, info_, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 8,
                     rgb ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_BASE,
                     PNG_FILTER_TYPE_BASE);
        png_write_info(png_, info_);
        if (rgb) png_set_filler(png_, 0, PNG_FILLER_AFTER);
        for (int y = 0; y < image.height; ++y) png_write_row(png_, image.pixel(0, y));
        png_write_end(png_, nullptr);
    }

private:
    png_structp png_ = nullptr;
    png_infop info_ = nullptr;
};

}  // namespace

void write_png(const std::filesystem::path& path, const Image& image, const PngOptions& opt) {
    if (image.width <= 0 || image.height <= 0) throw RenderError("cannot write an empty image to " + path.string());
    const std::filesystem::path tmp = path.string() + ".tmp";
    const std::string where = tmp.string();
    {
        File f(std::fopen(tmp.c_str(), "wb"));
        if (!f) throw RenderError("cannot write " + where);
        try {
            PngWriter w(where);
            png_init_io(w.png(), f.get());
            w.write(image, opt);
        } catch (...) {
            f.reset();
            std::filesystem::remove(tmp);
            throw;
        }
        if (std::fflush(f.get()) != 0) {
            f.reset();
            std::filesystem::remove(tmp);
            throw RenderError("cannot write " + where + " (disk full?)");
        }
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) {
        std::filesystem::remove(tmp);
        throw RenderError("cannot rename " + where + " to " + path.string() + ": " + ec.message());
    }
}

std::string encode_png(const Image& image, const PngOptions& opt) {
    if (image.width <= 0 || image.height <= 0) throw RenderError("cannot encode an empty image");
    std::string out;
    const std::string where = "in memory";
    PngWriter w(where);
    png_set_write_fn(
        w.png(), &out,
        [](png_structp p, png_bytep data, png_size_t n) {
            static_cast<std::string*>(png_get_io_ptr(p))->append(reinterpret_cast<const char*>(data), n);
        },
        [](png_structp) {});
    w.write(image, opt);
    return out;
}

Image read_png(const std::filesystem::path& path) {
    const std::string where = path.string();
    File f(std::fopen(path.c_str(), "rb"));
    if (!f) throw RenderError("cannot read " + where);
    unsigned char sig[8] = {};
    if (std::fread(sig, 1, 8, f.get()) != 8 || png_sig_cmp(sig, 0, 8) != 0)
        throw RenderError(where + " is not a PNG file");
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, const_cast<std::string*>(&where),
                                             png_throw, png_quiet);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    struct Guard {
        png_structp& p;
        png_infop& i;
        ~Guard() { png_destroy_read_struct(&p, &i, nullptr); }
    } guard{png, info};
    if (!info) throw RenderError("out of memory reading " + where);
    png_init_io(png, f.get());
    png_set_sig_bytes(png, 8);
    png_read_info(png, info);
    const auto w = png_get_image_width(png, info), h = png_get_image_height(png, info);
    if (w == 0 || h == 0 || w > 65536 || h > 65536) throw RenderError(where + ": implausible size");
    // Normalise every colour type and depth to 8-bit RGBA.
    png_set_expand(png);
    png_set_strip_16(png);
    png_set_gray_to_rgb(png);
    png_set_add_alpha(png, 0xFF, PNG_FILLER_AFTER);
    png_set_interlace_handling(png);
    png_read_update_info(png, info);
    if (png_get_rowbytes(png, info) != static_cast<std::size_t>(w) * 4)
        throw RenderError(where + ": unsupported PNG layout");
    Image img(static_cast<int>(w), static_cast<int>(h));
    std::vector<png_bytep> rows(h);
    for (png_uint_32 y = 0; y < h; ++y) rows[y] = img.pixel(0, static_cast<int>(y));
    png_read_image(png, rows.data());
    png_read_end(png, nullptr);
    return img;
}

ImageDiff compare(const Image& a, const Image& b, int tolerance) {
    ImageDiff d;
    if (a.width != b.width || a.height != b.height) {
        d.same_size = false;
        d.max = 255;
        d.mean = 255;
        d.diff = Image(std::max(a.width, b.width), std::max(a.height, b.height));
        for (std::size_t k = 0; k < d.diff.rgba.size(); k += 4) {
            d.diff.rgba[k] = 255;
            d.diff.rgba[k + 3] = 255;
        }
        d.pixels = static_cast<std::int64_t>(d.diff.width) * d.diff.height;
        d.differing = d.pixels;
        return d;
    }
    d.diff = Image(a.width, a.height);
    d.pixels = static_cast<std::int64_t>(a.width) * a.height;
    std::uint64_t sum = 0;
    for (std::size_t k = 0; k < a.rgba.size(); k += 4) {
        bool differs = false;
        for (int c = 0; c < 4; ++c) {
            const int delta = std::abs(int(a.rgba[k + c]) - int(b.rgba[k + c]));
            sum += static_cast<std::uint64_t>(delta);
            d.max = std::max(d.max, delta);
            differs |= delta > tolerance;
            if (c < 3) d.diff.rgba[k + c] = static_cast<std::uint8_t>(std::min(255, delta * 4));
        }
        // Alpha differences show as magenta so they are not invisible in the diff image.
        const int da = std::abs(int(a.rgba[k + 3]) - int(b.rgba[k + 3]));
        if (da > 0) {
            d.diff.rgba[k] = static_cast<std::uint8_t>(std::max<int>(d.diff.rgba[k], std::min(255, da * 4)));
            d.diff.rgba[k + 2] = static_cast<std::uint8_t>(std::max<int>(d.diff.rgba[k + 2], std::min(255, da * 4)));
        }
        d.diff.rgba[k + 3] = 255;
        d.differing += differs ? 1 : 0;
    }
    d.mean = a.rgba.empty() ? 0.0 : static_cast<double>(sum) / static_cast<double>(a.rgba.size());
    return d;
}

}  // namespace impulse::render
