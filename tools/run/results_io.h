// Reading back what runs wrote: whole files, summary.json fields, and CSV columns. For sweep,
// merge and paper, which combine finished run folders (and for nothing on a run's hot path).
#pragma once
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace impulse::cli {

std::string slurp(const std::filesystem::path& p);  // "" if unreadable

// Reads the whole of `f` into `bytes` if it is a regular file of at most `max_bytes` (a FIFO or
// /dev/zero would block or never end, a huge file would exhaust memory). Returns "" or why not,
// starting with the file's name: "not a regular file", "N bytes; WHAT is at most LIMIT (this is
// not one)", "cannot read".
std::string read_bounded_file(const std::filesystem::path& f, std::uintmax_t max_bytes, const std::string& what,
                              const std::string& limit, std::string& bytes);

// summary.json is read with nlohmann-json, strictly (RFC 8259: no hex, NaN, comments or trailing
// commas). Empty text (no file) reads as a summary without fields; any other text that is not
// one JSON object throws std::runtime_error ("summary.json is damaged: ..."), as nothing read
// from it could be trusted. null is "not measured": absent, never 0.
//
// A top-level scalar of summary.json as text: a string's contents, true/false, a number as it
// was written ("" if absent, null or not a scalar).
std::string summary_field(const std::string& json, const std::string& key);
// The same as a number (NaN if absent, null or not a number).
double summary_number(const std::string& json, const std::string& key);
// A field of a nested object, e.g. summary_nested(json, "speed_fit", "v0") (NaN if absent).
double summary_nested(const std::string& json, const std::string& object, const std::string& key);
// A nested string field, e.g. summary_nested_text(json, "provenance", "commit") ("" if absent).
std::string summary_nested_text(const std::string& json, const std::string& object, const std::string& key);

// A CSV with a header row and numeric cells: columns by name. Empty when unreadable.
using Columns = std::map<std::string, std::vector<double>>;
Columns read_csv(const std::filesystem::path& p);

// A run folder's clusters.csv as counts indexed by cluster size S (index 0 unused); empty when
// the file is missing.
std::vector<std::int64_t> cluster_counts(const std::filesystem::path& dir);

// A run's approach speeds |g_n| of disk-disk collisions (velocity.csv: equal bins over
// [0, 8 <v>], counts for all collisions and for a rare disk hitting a frequent one). `count` is
// the histogram the model's P(v) is built from: rare-on-frequent when it holds at least
// kMinRareOnFrequent collisions, else all (as the run's own speed_fit chooses).
inline constexpr double kMinRareOnFrequent = 1000;
struct ApproachSpeeds {
    std::vector<double> v, count;  // bin centres, counts of the chosen histogram
    bool rare_on_frequent = false;  // which one was chosen
    double collisions = 0;          // its total count
    double rare_on_frequent_collisions = 0;
    std::string data() const { return rare_on_frequent ? "rare_on_frequent" : "all"; }
    // e.g. "measured rare-on-frequent approach speeds (flux-weighted, 200 bins), 123456 collisions"
    std::string describe() const;
    // Why that histogram: "at least 1000 rare-on-frequent collisions" or "only N ... (< 1000)".
    std::string why() const;
};
// Reads DIR/velocity.csv into `s`. Returns an error message naming the file ("" when fine).
std::string read_approach_speeds(const std::filesystem::path& dir, ApproachSpeeds& s);

}  // namespace impulse::cli
