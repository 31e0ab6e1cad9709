// Reading back what runs wrote: whole files, summary.json fields, and CSV columns. For sweep,
// merge and paper, which combine finished run folders (and for nothing on a run's hot path).
#pragma once
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace impulse::cli {

std::string slurp(const std::filesystem::path& p);  // "" if unreadable

// A top-level scalar of summary.json as text ("" if absent).
std::string summary_field(const std::string& json, const std::string& key);
// The same as a number (NaN if absent or not a number).
double summary_number(const std::string& json, const std::string& key);
// A field of a nested object, e.g. summary_nested(json, "speed_fit", "v0") (NaN if absent).
double summary_nested(const std::string& json, const std::string& object, const std::string& key);

// A CSV with a header row and numeric cells: columns by name. Empty when unreadable.
using Columns = std::map<std::string, std::vector<double>>;
Columns read_csv(const std::filesystem::path& p);

}  // namespace impulse::cli
