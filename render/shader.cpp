#include "shader.h"

#include <string>
#include <utility>

#include "gl.h"
#include "image.h"

namespace impulse::render {

extern const std::pair<std::string_view, std::string_view> kEmbeddedShaders[];
extern const int kEmbeddedShaderCount;

std::string_view shader_source(std::string_view name) {
    for (int k = 0; k < kEmbeddedShaderCount; ++k)
        if (kEmbeddedShaders[k].first == name) return kEmbeddedShaders[k].second;
    throw RenderError("no embedded shader named " + std::string(name));
}

namespace {

std::string info_log(unsigned object, bool program) {
    GLint n = 0;
    if (program)
        glGetProgramiv(object, GL_INFO_LOG_LENGTH, &n);
    else
        glGetShaderiv(object, GL_INFO_LOG_LENGTH, &n);
    std::string log(static_cast<std::size_t>(n > 0 ? n : 1), '\0');
    if (program)
        glGetProgramInfoLog(object, n, nullptr, log.data());
    else
        glGetShaderInfoLog(object, n, nullptr, log.data());
    while (!log.empty() && (log.back() == '\0' || log.back() == '\n')) log.pop_back();
    return log;
}

}  // namespace

unsigned compile_shader(unsigned stage, std::string_view name, std::string_view source,
                        const std::string& defines) {
    // Defines go after the #version line, which GLSL requires to come first.
    std::string text(source);
    if (!defines.empty()) {
        const auto eol = text.find('\n');
        const auto at = (text.rfind("#version", 0) == 0 && eol != std::string::npos) ? eol + 1 : 0;
        text.insert(at, defines + "\n#line 2\n");
    }
    const unsigned s = glCreateShader(stage);
    const char* p = text.c_str();
    glShaderSource(s, 1, &p, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        const std::string log = info_log(s, false);
        glDeleteShader(s);
        throw RenderError("shader " + std::string(name) + " does not compile: " + log);
    }
    return s;
}

Program::Program(std::string_view vertex, std::string_view fragment, const std::string& defines) {
    const unsigned vs = compile_shader(GL_VERTEX_SHADER, vertex, shader_source(vertex), defines);
    unsigned fs = 0;
    try {
        fs = compile_shader(GL_FRAGMENT_SHADER, fragment, shader_source(fragment), defines);
    } catch (...) {
        glDeleteShader(vs);
        throw;
    }
    id_ = glCreateProgram();
    glAttachShader(id_, vs);
    glAttachShader(id_, fs);
    glLinkProgram(id_);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(id_, GL_LINK_STATUS, &ok);
    if (!ok) {
        const std::string log = info_log(id_, true);
        glDeleteProgram(id_);
        throw RenderError("program " + std::string(vertex) + " + " + std::string(fragment) +
                          " does not link: " + log);
    }
}

Program::~Program() {
    if (id_) glDeleteProgram(id_);
}

void Program::use() const { glUseProgram(id_); }

int Program::uniform(const char* name) const { return glGetUniformLocation(id_, name); }

}  // namespace impulse::render
