#include "run/scene_file.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <toml++/toml.h>

#include "scene_keys.h"

namespace impulse::cli {

namespace {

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
// refused before the TOML reader sees it (prescan below): toml++ 3.3 overflows its stack while parsing a header
// 200 000 deep (CLI11, before it, took 3 GB and 39 s for 20 000). Inline tables and arrays are
// bounded by toml++ itself (256 levels).
constexpr int kMaxNesting = 8;

// A non-ASCII character outside a comment is refused before toml++ sees it as well: toml++ 3.3
// (Debian 12's) reaches __builtin_unreachable() in its Unicode whitespace table for U+00A1 to
// U+0499 in a quoted key, after a value, or after a line-ending backslash (upstream issue 190,
// fixed after 3.3; the scene fuzzer found it). Outside strings such a character is invalid TOML
// anyway, and inside one it could only be refused later: every scene key and value is ASCII.
//
// "LINE: ..." or "LINE:COLUMN: ..." for the first thing refused, empty if none is. A small lexer:
// comments and string contents are skipped as TOML skips them, and a dotted name is a run of
// bare-key characters, quoted segments, blanks and dots, wherever it stands (a header, the left
// of '=', a key inside an inline table). A float value (1.5) counts as two levels, harmlessly.
std::string prescan(const std::string& text) {
    int line = 1, dots = 0;
    std::size_t line_start = 0;
    const std::size_t n = text.size();
    auto too_deep = [&] {
        return std::to_string(line) + ": a name nested deeper than " + std::to_string(kMaxNesting) +
               " levels (scene keys are section.key)";
    };
    auto non_ascii = [&](std::size_t i) {
        return std::to_string(line) + ":" + std::to_string(i - line_start + 1) +
               ": a non-ASCII character outside a comment (scene keys and values are ASCII)";
    };
    auto newline = [&](std::size_t i) {
        ++line;
        line_start = i + 1;
    };
    for (std::size_t i = 0; i < n; ++i) {
        const char c = text[i];
        if (static_cast<unsigned char>(c) >= 0x80) return non_ascii(i);
        if (c == '\n') {
            newline(i);
            dots = 0;
        } else if (c == '#') {
            while (i + 1 < n && text[i + 1] != '\n') ++i;
        } else if (c == '"' || c == '\'') {
            // A string is one segment of a name (a quoted key) or a value: skip its contents,
            // counting the lines of a multi-line one.
            const bool multi = text.compare(i, 3, std::string(3, c)) == 0;
            i += multi ? 3 : 1;
            for (; i < n; ++i) {
                if (static_cast<unsigned char>(text[i]) >= 0x80) return non_ascii(i);
                if (c == '"' && text[i] == '\\') {
                    if (i + 1 < n && text[i + 1] == '\n') newline(i + 1);
                    ++i;
                } else if (text[i] == '\n') {
                    newline(i);
                    if (!multi) break;  // a single-line string ends here (toml++ refuses it)
                } else if (text[i] == c && (!multi || text.compare(i, 3, std::string(3, c)) == 0)) {
                    if (multi) {
                        i += 2;
                        while (i + 1 < n && text[i + 1] == c) ++i;  // """a"""" is a" (TOML allows two)
                    }
                    break;
                }
            }
            if (i < n && text[i] == '\n') dots = 0;
        } else if (c == '.') {
            if (++dots + 1 > kMaxNesting) return too_deep();
        } else if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == ' ' || c == '\t')) {
            dots = 0;  // '=', '[', ']', '{', '}', ',' and anything else end a name
        }
    }
    return {};
}

// A TOML value as the key table's text, or why it does not fit the key: the TOML type is
// checked first (a string is never read as a number), then the key's own reader checks the
// value (range, integral, one of the names).
std::optional<std::string> value_text(const toml::node& node, SceneValue type, std::string& out) {
    auto got = [&]() -> std::string {
        switch (node.type()) {
        case toml::node_type::string: return "the string '" + quoted_part(node.as_string()->get()) + "'";
        case toml::node_type::integer: return "the integer " + std::to_string(node.as_integer()->get());
        case toml::node_type::floating_point: return "the float " + format_double(node.as_floating_point()->get());
        case toml::node_type::boolean: return node.as_boolean()->get() ? "true" : "false";
        case toml::node_type::array: return "an array";
        case toml::node_type::table: return "a table";
        default: return "a date or time";
        }
    };
    switch (type) {
    case SceneValue::Number:
        if (const auto* i = node.as_integer()) out = std::to_string(i->get());
        else if (const auto* f = node.as_floating_point()) out = format_double(f->get());
        else return "expected a number, got " + got();
        return std::nullopt;
    case SceneValue::Integer:
        if (const auto* i = node.as_integer()) out = std::to_string(i->get());
        else if (const auto* f = node.as_floating_point()) out = format_double(f->get());  // 2e6
        else return "expected an integer, got " + got();
        return std::nullopt;
    case SceneValue::Boolean:
        if (const auto* b = node.as_boolean()) out = b->get() ? "true" : "false";
        else return "expected true or false, got " + got();
        return std::nullopt;
    case SceneValue::String:
        if (const auto* s = node.as_string()) out = s->get();
        else return "expected a string, got " + got();
        return std::nullopt;
    }
    return "unknown value type";
}

bool is_section(const std::string& name) {
    for (const auto& k : scene_keys())
        if (k.name.compare(0, name.size() + 1, name + ".") == 0) return true;
    return false;
}

// One value of the file by its full name, with where its key stands.
struct Entry {
    std::string name;
    const toml::node* node;  // null: an empty table that is no section
    bool quoted_dot;         // a segment was a quoted key holding a '.': never a scene key
    toml::source_position at;
};

// Every value of the table, by full name; tables that are sections (or unknown) are walked into.
void flatten(const toml::table& table, const std::string& prefix, bool quoted_dot, std::vector<Entry>& out) {
    for (const auto& [key, node] : table) {
        const std::string name = prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str());
        const bool qd = quoted_dot || key.str().find('.') != std::string_view::npos;
        const auto* sub = node.as_table();
        if (sub && !find_scene_key(name) && !sub->empty() && !qd) {
            flatten(*sub, name, qd, out);
            continue;
        }
        if (sub && !find_scene_key(name) && is_section(name)) continue;  // [hopper] with no keys
        out.push_back({name, sub && !find_scene_key(name) ? nullptr : &node, qd, key.source().begin});
    }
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
    if (ec && ec != std::errc::no_such_file_or_directory) return file + ": " + ec.message();  // a link loop, no permission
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
        if (auto err = read_scene_file(src.file, text); !err.empty()) return {SceneDef{}, printable(err), {}};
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

// `where` for an error about the TOML text: "FILE:LINE:COLUMN: ".
std::string at(const std::string& file, const toml::source_position& p) {
    return file + ":" + std::to_string(p.line) + ":" + std::to_string(p.column) + ": ";
}

// A --set value is read as a TOML value (8, 1e6, 0x10, 1_000_000, true, "class", 'class'); when
// it is not one, or is not of the key's type, it is the bare text (less one pair of double
// quotes), read by the key's own reader as before toml++: --set output.colour_by=class, without
// shell-escaped quotes, still works, as do --set output.movie=1 and --set hopper.opening="8".
// Returns the text for set_scene_key.
std::string set_value_text(const SceneKey& key, const std::string& value) {
    if (!prescan("v = " + value).empty()) return value;  // what toml++ must not see: bare text
    try {
        const toml::table t = toml::parse(std::string_view("v = " + value), std::string_view("--set"));
        const toml::node* v = t.get("v");
        std::string text;
        if (t.size() == 1 && v && !value_text(*v, key.type, text)) return text;
    } catch (const toml::parse_error&) {
    }
    if (value.size() >= 2 && value.front() == '"' && value.back() == '"') return value.substr(1, value.size() - 2);
    return value;
}

// `file` empty: no scene file, defaults only.
SceneResult load_text(const std::string& text, const std::string& file,
                      const std::vector<std::string>& sets) {
    SceneResult res;
    std::map<std::string, int> line_of;  // key -> line in the file, for validation errors
    if (!file.empty()) {
        if (auto err = prescan(text); !err.empty()) {
            res.error = file + ":" + err;
            return res;
        }
        toml::table table;
        try {
            table = toml::parse(std::string_view(text), std::string_view(file));
        } catch (const toml::parse_error& e) {
            res.error = at(file, e.source().begin) + "not valid TOML: " + quoted_part(e.description(), 200);  // toml++ may quote a megabyte-long key
            return res;
        }
        std::vector<Entry> entries;
        flatten(table, "", false, entries);
        // toml++ keeps a table's keys sorted by name: apply them in file order, so that the error
        // reported is the first one in the file.
        std::stable_sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
            return a.at.line != b.at.line ? a.at.line < b.at.line : a.at.column < b.at.column;
        });
        for (const auto& e : entries) {
            const std::string where = file + ":" + std::to_string(e.at.line) + ": ";
            const SceneKey* key = e.quoted_dot ? nullptr : find_scene_key(e.name);
            if (!key) {
                const std::string why = is_section(e.name) ? "is a section, not a key (write [" + e.name + "] and its keys under it)"
                           : e.quoted_dot ? "unknown key (a quoted name with a dot is one key, not section.key)"
                                          : unknown_key_reason(e.name);
                res.error = where + quoted_part(e.name) + ": " + why;
                return res;
            }
            std::string value;
            if (auto why = value_text(*e.node, key->type, value)) {
                res.error = where + e.name + ": " + *why;
                return res;
            }
            if (auto err = set_scene_key(res.scene, e.name, value)) {
                res.error = where + err->message();
                return res;
            }
            line_of[e.name] = static_cast<int>(e.at.line);
        }
    }
    std::map<std::string, std::string> from_set;  // key -> the KEY=VALUE text given, for errors
    for (const auto& s : sets) {
        const auto eq = s.find('=');
        if (eq == std::string::npos || eq == 0) {
            res.error = "--set " + quoted_part(s) + ": expected KEY=VALUE";
            return res;
        }
        const std::string name = s.substr(0, eq);
        const SceneKey* key = find_scene_key(name);
        const std::string value = key ? set_value_text(*key, s.substr(eq + 1)) : s.substr(eq + 1);
        // The error names what was typed, key and value, so a long command line shows which --set.
        if (auto err = set_scene_key(res.scene, name, value)) {
            res.error = "--set " + quoted_part(s) + ": " + err->reason;
            return res;
        }
        line_of.erase(name);
        from_set[name] = quoted_part(s);
    }
    // A short run with the default discard: the default (150000) would exceed run.events below
    // 150000 and leave little to measure below 600000, so a run under four times it discards a
    // quarter of its collisions instead, and says so. Nor does it wait, by default, for every
    // disk to be replaced once (run.discard_replacements = 1): a few hundred thousand collisions
    // are too few for that, and the run would end with nothing measured. A value the user gave
    // is kept as given (a discard over run.events stays an error); the default-length run is
    // unchanged.
    RunDef& r = res.scene.run;
    const RunDef defaults;
    auto given = [&](const char* k) { return line_of.count(k) || from_set.count(k); };
    if (!given("run.discard") && r.discard == defaults.discard && r.events >= 0 && r.events / 4 < defaults.discard) {
        r.discard = r.events / 4;
        res.note = "run.events = " + std::to_string(r.events) + " is short: discarding " + std::to_string(r.discard) +
                   " collisions, not " + std::to_string(defaults.discard);
        if (!given("run.discard_replacements") && r.discard_replacements == defaults.discard_replacements &&
            disks_leave(res.scene)) {
            r.discard_replacements = 0;
            res.note += ", without waiting for every disk to be replaced once (run.discard_replacements = 0)";
        }
    }
    if (auto err = validate(res.scene)) {
        std::string where;
        if (auto l = line_of.find(err->key); l != line_of.end()) where = file + ":" + std::to_string(l->second) + ": ";
        else if (auto f = from_set.find(err->key); f != from_set.end()) {
            res.error = "--set " + f->second + ": " + err->reason;
            return res;
        } else if (!file.empty()) where = file + ": ";
        res.error = where + err->message();
    }
    return res;
}

}  // namespace

std::string without_comment_lines(const std::string& text) {
    std::string o;
    std::size_t b = 0;
    while (b < text.size()) {
        std::size_t e = text.find('\n', b);
        e = e == std::string::npos ? text.size() : e + 1;
        const std::size_t first = text.find_first_not_of(" \t", b);
        if (first >= e || text[first] != '#') o.append(text, b, e - b);
        b = e;
    }
    return o;
}

}  // namespace impulse::cli
