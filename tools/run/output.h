// Output files: every file is written to "<name>.tmp" and renamed when complete, so a final name
// never holds a half-written file . A tiny JSON writer for summary.json.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace impulse::cli {

// Writes `content` to `path` atomically (temporary file in the same folder, then rename).
// Throws std::runtime_error naming the path on failure.
void write_file_atomic(const std::filesystem::path& path, const std::string& content);

// Creates the output folder (and parents). Returns an error message, empty on success.
std::string make_output_dir(const std::filesystem::path& dir);

// Builds a JSON object incrementally; keys in insertion order, doubles round-trip exactly.
class Json {
public:
    Json& add(const std::string& key, double v);
    Json& add(const std::string& key, std::int64_t v);
    Json& add(const std::string& key, std::uint64_t v);
    Json& add(const std::string& key, int v) { return add(key, static_cast<std::int64_t>(v)); }
    Json& add(const std::string& key, bool v);
    Json& add(const std::string& key, const std::string& v);
    Json& add(const std::string& key, const char* v) { return add(key, std::string(v)); }
    Json& add(const std::string& key, const std::vector<std::string>& v);
    Json& add(const std::string& key, const Json& object);
    // Appends every field of `other`, in its order.
    Json& append(const Json& other);
    std::string str(int indent = 0) const;

private:
    std::vector<std::pair<std::string, std::string>> fields_;  // key, raw JSON value
    std::vector<Json> children_;
};

std::string json_quote(const std::string& s);

// One number through a printf format ("%.3f"), for tables and reports.
std::string fmt(const char* format, double v);

}  // namespace impulse::cli
