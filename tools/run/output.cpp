#include "run/output.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include "scene_keys.h"

namespace impulse::cli {

void write_file_atomic(const std::filesystem::path& path, const std::string& content) {
    std::filesystem::path tmp = path;
    tmp += ".tmp";
    std::error_code ec;
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) throw std::runtime_error(tmp.string() + ": cannot open for writing");
        out.write(content.data(), static_cast<std::streamsize>(content.size()));
        out.flush();
        if (out) out.close();
        if (!out) {
            // A disk full or a file size limit: the temporary goes, as it never completes.
            out.close();
            std::filesystem::remove(tmp, ec);
            throw std::runtime_error(path.string() + ": write failed (disk full or a file size limit)");
        }
    }
    std::filesystem::rename(tmp, path, ec);
    if (ec) {
        std::filesystem::remove(tmp, ec);
        throw std::runtime_error(path.string() + ": cannot rename into place: " + ec.message());
    }
}

std::string make_output_dir(const std::filesystem::path& dir) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return dir.string() + ": cannot create the output folder: " + ec.message();
    if (!std::filesystem::is_directory(dir)) return dir.string() + ": is not a folder";
    // Probe that it is writable now rather than after a long run.
    const auto probe = dir / ".impulse-write-test.tmp";
    {
        std::ofstream out(probe);
        if (!out) return dir.string() + ": the output folder is not writable";
    }
    std::filesystem::remove(probe, ec);
    return {};
}

std::string json_quote(const std::string& s) {
    std::string o = "\"";
    for (char c : s) {
        switch (c) {
            case '"': o += "\\\""; break;
            case '\\': o += "\\\\"; break;
            case '\n': o += "\\n"; break;
            case '\t': o += "\\t"; break;
            default:
                if (static_cast<unsigned char>(c) < 0x20) {
                    char buf[8];
                    std::snprintf(buf, sizeof buf, "\\u%04x", c);
                    o += buf;
                } else {
                    o += c;
                }
        }
    }
    return o + "\"";
}

Json& Json::add(const std::string& k, double v) {
    // JSON has no inf/nan: null says "not available".
    fields_.emplace_back(k, std::isfinite(v) ? format_double(v) : "null");
    return *this;
}
Json& Json::add(const std::string& k, std::int64_t v) {
    fields_.emplace_back(k, std::to_string(v));
    return *this;
}
Json& Json::add(const std::string& k, std::uint64_t v) {
    fields_.emplace_back(k, std::to_string(v));
    return *this;
}
Json& Json::add(const std::string& k, bool v) {
    fields_.emplace_back(k, v ? "true" : "false");
    return *this;
}
Json& Json::add(const std::string& k, const std::string& v) {
    fields_.emplace_back(k, json_quote(v));
    return *this;
}
Json& Json::add(const std::string& k, const std::vector<std::string>& v) {
    std::string a = "[";
    for (std::size_t i = 0; i < v.size(); ++i) a += (i ? ", " : "") + json_quote(v[i]);
    fields_.emplace_back(k, a + "]");
    return *this;
}
Json& Json::append(const Json& other) {
    for (const auto& [k, v] : other.fields_) {
        if (!v.empty() && v[0] == '\x01') add(k, other.children_[std::stoul(v.substr(1))]);
        else fields_.emplace_back(k, v);
    }
    return *this;
}
Json& Json::add(const std::string& k, const Json& object) {
    fields_.emplace_back(k, "\x01" + std::to_string(children_.size()));
    children_.push_back(object);
    return *this;
}

std::string Json::str(int indent) const {
    const std::string pad(static_cast<std::size_t>(indent + 2), ' ');
    std::string o = "{\n";
    for (std::size_t i = 0; i < fields_.size(); ++i) {
        const auto& [k, v] = fields_[i];
        o += pad + json_quote(k) + ": ";
        if (!v.empty() && v[0] == '\x01') o += children_[std::stoul(v.substr(1))].str(indent + 2);
        else o += v;
        o += i + 1 < fields_.size() ? ",\n" : "\n";
    }
    return o + std::string(static_cast<std::size_t>(indent), ' ') + "}";
}

std::string fmt(const char* format, double v) {
    char b[64];
    std::snprintf(b, sizeof b, format, v);
    return b;
}

}  // namespace impulse::cli
