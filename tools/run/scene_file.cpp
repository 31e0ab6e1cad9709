#include "run/scene_file.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iterator>
#include <fstream>
#include <sstream>

#include "scene_keys.h"

namespace impulse::cli {

namespace {

// Line number of `section.key = ...` in the file text, 0 if not found.
int line_of(const std::string& text, const std::string& fullname) {
    const auto dot = fullname.find('.');
    const std::string section = fullname.substr(0, dot), key = fullname.substr(dot + 1);
    std::istringstream in(text);
    std::string line, current;
    int n = 0;
    while (std::getline(in, line)) {
        ++n;
        const auto b = line.find_first_not_of(" \t");
        if (b == std::string::npos) continue;
        std::string t = line.substr(b);
        if (t[0] == '[') {
            current = t.substr(1, t.find(']') - 1);
            continue;
        }
        const auto eq = t.find('=');
        if (eq == std::string::npos) continue;
        std::string k = t.substr(0, eq);
        while (!k.empty() && (k.back() == ' ' || k.back() == '\t')) k.pop_back();
        if ((current == section && k == key) || k == fullname) return n;
    }
    return 0;
}

// Error lines quote what the user wrote; a binary or mis-encoded file must not put raw bytes
// (or a carriage return) on the terminal: anything outside printable ASCII becomes \xNN.
std::string printable(const std::string& text) {
    std::string out;
    for (unsigned char c : text) {
        if (c >= 0x20 && c < 0x7f) {
            out += static_cast<char>(c);
        } else {
            char buf[5];
            std::snprintf(buf, sizeof buf, "\\x%02x", c);
            out += buf;
        }
    }
    return out;
}

SceneResult load_text(const std::string& text, const std::string& file,
                      const std::vector<std::string>& sets);

// A scene key is section.key: a table header or a dotted key nested deeper than kMaxNesting is
// refused before the TOML reader sees it (a header nested 20 000 deep took it 3 GB and 39 s).
constexpr int kMaxNesting = 8;

// "LINE: ..." for the first line nested too deep, empty if none is.
std::string check_nesting(const std::string& text) {
    std::istringstream in(text);
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
        ++n;
        const auto b = line.find_first_not_of(" \t");
        if (b == std::string::npos || line[b] == '#') continue;
        // The name: inside [..] or [[..]] for a header, before '=' for a key.
        std::size_t end = line[b] == '[' ? line.find(']', b) : line.find('=', b);
        if (end == std::string::npos) end = line.size();
        const auto dots = std::count(line.begin() + static_cast<std::ptrdiff_t>(b),
                                     line.begin() + static_cast<std::ptrdiff_t>(end), '.');
        if (dots + 1 > kMaxNesting)
            return std::to_string(n) + ": a name nested " + std::to_string(dots + 1) + " deep; at most " +
                   std::to_string(kMaxNesting) + " levels (scene keys are section.key)";
    }
    return {};
}

}  // namespace

// The scene file's text, or an error. Only a regular file is read, and at most kMaxSceneBytes of
// it: a directory, a FIFO (open() would block), a device such as /dev/zero (endless) or a huge
// file is refused by what it is before anything is read. A NUL byte is refused (it would cut the
// value it sits in short); a UTF-8 byte-order mark at the start is dropped, as editors write one.
constexpr std::uintmax_t kMaxSceneBytes = 1 << 20;

std::string read_scene_file(const std::string& file, std::string& text) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::file_status st = fs::status(file, ec);
    if (ec || !fs::exists(st)) return file + ": no such scene file";
    if (fs::is_directory(st)) return file + ": is a directory, not a scene file";
    if (!fs::is_regular_file(st))
        return file + ": is not a regular file (a FIFO, a device or a socket); give a scene file";
    const std::uintmax_t size = fs::file_size(file, ec);
    if (ec) return file + ": cannot read the scene file";
    if (size > kMaxSceneBytes)
        return file + ": is " + std::to_string(size) + " bytes; a scene file is at most 1 MiB";
    std::ifstream in(file, std::ios::binary);
    if (!in) return file + ": cannot read the scene file";
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (text.size() > kMaxSceneBytes) return file + ": grew past 1 MiB while being read";
    if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);
    if (const auto nul = text.find('\0'); nul != std::string::npos) {
        const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(nul), '\n');
        return file + ":" + std::to_string(line) + ": a NUL byte: not a text file";
    }
    return {};
}

SceneResult load_scene(const SceneSource& src) {
    std::string text;
    if (!src.file.empty())
        if (auto err = read_scene_file(src.file, text); !err.empty()) return {SceneDef{}, printable(err)};
    SceneResult r = load_text(text, src.file, src.sets);
    r.error = printable(r.error);
    return r;
}

SceneResult load_scene_text(const std::string& text, const std::string& name,
                            const std::vector<std::string>& sets) {
    SceneResult r = load_text(text, name.empty() ? std::string("(scene)") : name, sets);
    r.error = printable(r.error);
    return r;
}

namespace {

// `file` empty: no scene file, defaults only.
SceneResult load_text(const std::string& text, const std::string& file,
                      const std::vector<std::string>& sets) {
    SceneResult res;
    const SceneSource src{file, sets};
    if (!src.file.empty()) {
        if (auto err = check_nesting(text); !err.empty()) {
            res.error = src.file + ":" + err;
            return res;
        }
        std::vector<CLI::ConfigItem> items;
        try {
            std::istringstream is(text);
            items = CLI::ConfigTOML().from_config(is);
        } catch (const CLI::Error& e) {
            res.error = src.file + ": not a valid scene file: " + e.what();
            return res;
        }
        for (const auto& item : items) {
            if (item.name == "--" || item.name == "++") continue;  // CLI11 section markers
            const std::string name = item.fullname();
            const int line = line_of(text, name);
            const std::string where = src.file + (line ? ":" + std::to_string(line) : "") + ": ";
            if (item.inputs.size() != 1) {
                res.error = where + name + ": expected a single value";
                return res;
            }
            if (auto err = set_scene_key(res.scene, name, item.inputs[0])) {
                res.error = where + err->message();
                return res;
            }
        }
    }
    for (const auto& s : src.sets) {
        const auto eq = s.find('=');
        if (eq == std::string::npos || eq == 0) {
            res.error = "--set " + s + ": expected KEY=VALUE";
            return res;
        }
        std::string value = s.substr(eq + 1);
        if (value.size() >= 2 && value.front() == '"' && value.back() == '"')
            value = value.substr(1, value.size() - 2);
        if (auto err = set_scene_key(res.scene, s.substr(0, eq), value)) {
            res.error = "--set " + err->message();
            return res;
        }
    }
    if (auto err = validate(res.scene)) {
        std::string where;
        if (!src.file.empty()) {
            const int line = line_of(text, err->key);
            where = src.file + (line ? ":" + std::to_string(line) : "") + ": ";
        }
        res.error = where + err->message();
    }
    return res;
}

}  // namespace

}  // namespace impulse::cli
