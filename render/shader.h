// GLSL programs from the sources embedded at build time (shaders/*.glsl, see
// cmake/embed_shaders.cmake). Variants are made Magnum's way: `#define` lines inserted after the
// #version line. Compile and link errors throw RenderError carrying the file name and GLSL log.
#pragma once
#include <string>
#include <string_view>

namespace impulse::render {

// The embedded source of shaders/<name>; throws RenderError for an unknown name.
std::string_view shader_source(std::string_view name);

class Program {
public:
    Program(std::string_view vertex, std::string_view fragment, const std::string& defines = "");
    ~Program();
    Program(const Program&) = delete;
    Program& operator=(const Program&) = delete;

    void use() const;
    int uniform(const char* name) const;  // -1 if the linker dropped it
    unsigned id() const { return id_; }

private:
    unsigned id_ = 0;
};

// Compiles one stage from source text (for tests of the error path); throws RenderError.
unsigned compile_shader(unsigned stage, std::string_view name, std::string_view source,
                        const std::string& defines = "");

}  // namespace impulse::render
