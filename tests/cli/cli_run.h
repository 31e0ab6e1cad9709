// What the tests of the real `impulse` binary share: running it, reading what it wrote, and the
// parts of its outputs that must repeat from one run of a scene to the next. Each test binary
// passes its own name to scratch_in, so that two of them running at once never share a folder.
#pragma once
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace cli_run {

namespace fs = std::filesystem;

struct Result {
    int code;
    std::string out, err;
};

inline std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

// A fresh folder `name` under this test binary's scratch folder (its parent is created).
inline fs::path scratch_in(const char* binary, const std::string& name) {
    const fs::path d = fs::temp_directory_path() / (std::string(binary) + "-" + std::to_string(getpid())) / name;
    fs::remove_all(d);
    fs::create_directories(d.parent_path());
    return d;
}

// The binary run with `args` and standard input from `input`; its exit code, stdout, stderr.
inline Result run_impulse(const fs::path& io, const std::string& args, const std::string& input) {
    fs::create_directories(io);
    const std::string cmd = std::string(IMPULSE_BIN) + " " + args + " > " + (io / "out").string() + " 2> " +
                            (io / "err").string() + " < " + input;
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(io / "out"), slurp(io / "err")};
}

// summary.json without what differs from one run of the same scene to the next: wall-clock
// fields and provenance (command line, start time). Parsed strictly, so a damaged file fails.
inline std::string reproducible(const std::string& summary) {
    auto j = nlohmann::ordered_json::parse(summary);
    for (const char* k : {"wall_seconds", "events_per_second", "render_seconds", "snapshot_waits", "trajectory_waits",
                          "provenance"})
        j.erase(k);
    return j.dump(2);
}

// A text without its comment lines (scene.resolved.toml's provenance).
inline std::string uncommented(const std::string& text) {
    std::stringstream in(text);
    std::string o;
    for (std::string line; std::getline(in, line);)
        if (line.rfind("#", 0) != 0) o += line + "\n";
    return o;
}

}  // namespace cli_run
