#include "run/output.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include <nlohmann/json.hpp>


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
    if (dir.empty()) return "the output folder's name is empty";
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

namespace {
using nlohmann::ordered_json;
constexpr auto kReplace = ordered_json::error_handler_t::replace;
}  // namespace

std::string json_quote(const std::string& s) { return ordered_json(s).dump(-1, ' ', false, kReplace); }

std::string json_line(const ordered_json& v) {
    // nlohmann's compact form has no spaces; this one keeps ": " and ", " between fields.
    if (v.is_object()) {
        std::string o = "{";
        bool first = true;
        for (const auto& [k, x] : v.items()) {
            o += (first ? "" : ", ") + json_quote(k) + ": " + json_line(x);
            first = false;
        }
        return o + "}";
    }
    if (v.is_array()) {
        std::string o = "[";
        for (std::size_t i = 0; i < v.size(); ++i) o += (i ? ", " : "") + json_line(v[i]);
        return o + "]";
    }
    return v.dump(-1, ' ', false, kReplace);
}

std::string json_pretty(const ordered_json& v) { return v.dump(2, ' ', false, kReplace); }

Json::Json() : j_(std::make_unique<ordered_json>(ordered_json::object())) {}
Json::Json(const Json& other) : j_(std::make_unique<ordered_json>(*other.j_)) {}
Json& Json::operator=(const Json& other) {
    *j_ = *other.j_;
    return *this;
}
Json::~Json() = default;

Json& Json::add(const std::string& k, double v) {
    // JSON has no inf/nan: null says "not available".
    if (std::isfinite(v)) (*j_)[k] = v;
    else (*j_)[k] = nullptr;
    return *this;
}
Json& Json::add(const std::string& k, std::int64_t v) {
    (*j_)[k] = v;
    return *this;
}
Json& Json::add(const std::string& k, std::uint64_t v) {
    (*j_)[k] = v;
    return *this;
}
Json& Json::add(const std::string& k, bool v) {
    (*j_)[k] = v;
    return *this;
}
Json& Json::add(const std::string& k, const std::string& v) {
    (*j_)[k] = v;
    return *this;
}
Json& Json::add(const std::string& k, const std::vector<std::string>& v) {
    (*j_)[k] = v;
    return *this;
}
Json& Json::add(const std::string& k, const Json& object) {
    (*j_)[k] = *object.j_;
    return *this;
}
Json& Json::add(const std::string& k, const ordered_json& value) {
    (*j_)[k] = value;
    return *this;
}
Json& Json::add_null(const std::string& k) {
    (*j_)[k] = nullptr;
    return *this;
}
Json& Json::set_null(const std::vector<std::string>& keys) {
    for (const auto& k : keys)
        if (j_->contains(k)) (*j_)[k] = nullptr;
    return *this;
}
Json& Json::append(const Json& other) {
    for (const auto& [k, v] : other.j_->items()) (*j_)[k] = v;
    return *this;
}

std::string Json::str(int indent) const {
    std::string o = json_pretty(*j_);
    if (indent <= 0) return o;
    // Nested at `indent`: every line after the first shifted right.
    const std::string pad(static_cast<std::size_t>(indent), ' ');
    std::string shifted;
    for (char c : o) {
        shifted += c;
        if (c == '\n') shifted += pad;
    }
    return shifted;
}

std::string fmt(const char* format, double v) {
    char b[64];
    std::snprintf(b, sizeof b, format, v);
    return b;
}

}  // namespace impulse::cli
