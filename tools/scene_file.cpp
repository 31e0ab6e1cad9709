#include "scene_file.h"

#include <CLI/CLI.hpp>
#include <cstdio>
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

}  // namespace

SceneResult load_scene(const SceneSource& src) {
    std::string text;
    if (!src.file.empty()) {
        std::ifstream in(src.file);
        if (!in) return {SceneDef{}, printable(src.file + ": cannot read the scene file")};
        std::stringstream buf;
        buf << in.rdbuf();
        text = buf.str();
    }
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
