// Output files: every file is written to "<name>.tmp" and renamed when complete, so a final name
// never holds a half-written file. JSON (summary.json, model.json, sweep.json, the live API)
// through nlohmann-json, so that what is written is RFC 8259 whatever a string holds.
#pragma once
#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace impulse::cli {

// Writes `content` to `path` atomically (temporary file in the same folder, then rename).
// Throws std::runtime_error naming the path on failure.
void write_file_atomic(const std::filesystem::path& path, const std::string& content);

// Creates the output folder (and parents). Returns an error message, empty on success.
std::string make_output_dir(const std::filesystem::path& dir);

// Builds a JSON object incrementally; keys in insertion order (nlohmann::ordered_json), doubles
// round-trip exactly, and a double that is not finite is written as null ("not available").
class Json {
public:
    Json();
    Json(const Json& other);
    Json& operator=(const Json& other);
    ~Json();
    Json& add(const std::string& key, double v);
    Json& add(const std::string& key, std::int64_t v);
    Json& add(const std::string& key, std::uint64_t v);
    Json& add(const std::string& key, int v) { return add(key, static_cast<std::int64_t>(v)); }
    Json& add(const std::string& key, bool v);
    Json& add(const std::string& key, const std::string& v);
    Json& add(const std::string& key, const char* v) { return add(key, std::string(v)); }
    Json& add(const std::string& key, const std::vector<std::string>& v);
    Json& add(const std::string& key, const Json& object);
    Json& add(const std::string& key, const nlohmann::ordered_json& value);
    // null: a quantity that was not measured (a reader takes it as absent, never as 0).
    Json& add_null(const std::string& key);
    // `v` where `measured`, else null.
    Json& add_measured(const std::string& key, double v, bool measured) {
        return measured ? add(key, v) : add_null(key);
    }
    // Sets those of `keys` that are present to null, in place (what turned out not measured).
    Json& set_null(const std::vector<std::string>& keys);
    // Appends every field of `other`, in its order.
    Json& append(const Json& other);
    // Pretty-printed, two spaces per level (`indent` is where the first level starts).
    std::string str(int indent = 0) const;
    const nlohmann::ordered_json& value() const { return *j_; }

private:
    std::unique_ptr<nlohmann::ordered_json> j_;
};

// A string as a JSON string literal (escaped by nlohmann-json; bytes that are not UTF-8 become
// U+FFFD rather than an invalid file).
std::string json_quote(const std::string& s);
// One line, `{"a": 1, "b": [1, 2]}`: the live API's replies (and what scripts grep for).
std::string json_line(const nlohmann::ordered_json& v);
// Pretty-printed with two spaces per level: the files.
std::string json_pretty(const nlohmann::ordered_json& v);

// One number through a printf format ("%.3f"), for tables and reports.
std::string fmt(const char* format, double v);

}  // namespace impulse::cli
