// Continuing runs through the real binary: a finished run extended with `run --continue`, and
// runs that write a trajectory interrupted and resumed from their checkpoints, each compared
// file by file with one uninterrupted run of the same scene.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_run.h"

namespace fs = std::filesystem;

namespace {

using namespace cli_run;

fs::path scratch(const std::string& name) { return scratch_in("impulse-continue", name); }

Result impulse(const std::string& args) { return run_impulse(scratch("io"), args, "/dev/null"); }

// Every file under a folder with its bytes.
std::map<std::string, std::string> contents(const fs::path& dir) {
    std::map<std::string, std::string> m;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.is_regular_file()) m[fs::relative(e.path(), dir).string()] = slurp(e.path());
    return m;
}

// Each decoded frame of a movie as ffprobe (a second, independent demuxer and decoder) reads it:
// its time stamp and size, one line per frame. A key frame that starts an H.264 stream carries
// side data, which ffprobe prints as an extra field and an empty line: left out, and counted in
// `starts` (where a movie's encodings begin).
std::string ffprobe_frames(const fs::path& movie, int* starts = nullptr) {
    const fs::path out = scratch("ffprobe");
    const std::string cmd = "ffprobe -v error -select_streams v:0 -show_entries frame=pts_time,width,height "
                            "-of csv=p=0 " + movie.string() + " > " + out.string() + " 2>/dev/null";
    REQUIRE(std::system(cmd.c_str()) == 0);
    std::stringstream in(slurp(out));
    std::string frames;
    if (starts) *starts = 0;
    for (std::string line; std::getline(in, line);) {
        if (line.empty()) continue;
        if (line.back() == ',') {
            line.pop_back();
            if (starts) ++*starts;
        }
        frames += line + "\n";
    }
    return frames;
}

int count_lines(const std::string& s) {
    int n = 0;
    for (char c : s) n += c == '\n';
    return n;
}

// Starts `impulse run ARGS --out DIR` and stops it with SIGNAL 0.1 s after its first
// checkpoint.bin exists, so that it wrote on past the checkpoint.
void interrupted_run(const std::string& args, const fs::path& dir, const char* signal) {
    const std::string start = std::string("set -m; ") + IMPULSE_BIN + " run " + args + " --out " + dir.string() +
                              " 2>/dev/null & pid=$!; while [ ! -f " + (dir / "checkpoint.bin").string() +
                              " ] && kill -0 $pid 2>/dev/null; do sleep 0.02; done; sleep 0.1; kill -" + signal +
                              " $pid; wait $pid";
    std::system(("timeout 120 bash -c '" + start + "'").c_str());
    REQUIRE(fs::exists(dir / "checkpoint.bin"));
}

// The files two folders hold apart from those that differ by design (run.id: a random identity
// of each folder; summary.json and scene.resolved.toml: compared without timings and provenance;
// final.bin: its run identity), with `except` left out too.
void same_files(const fs::path& a, const fs::path& b, const std::vector<std::string>& except = {}) {
    CHECK(reproducible(slurp(a / "summary.json")) == reproducible(slurp(b / "summary.json")));
    CHECK(uncommented(slurp(a / "scene.resolved.toml")) == uncommented(slurp(b / "scene.resolved.toml")));
    auto files_a = contents(a), files_b = contents(b);
    for (auto* m : {&files_a, &files_b}) {
        for (const char* f : {"run.id", "summary.json", "scene.resolved.toml", "final.bin"}) m->erase(f);
        for (const auto& f : except) m->erase(f);
    }
    std::vector<std::string> names_a, names_b;
    for (const auto& [name, bytes] : files_a) names_a.push_back(name);
    for (const auto& [name, bytes] : files_b) names_b.push_back(name);
    CHECK(names_a == names_b);
    for (const auto& [name, bytes] : files_b) {
        INFO(name);
        CHECK(files_a[name] == bytes);
    }
}

// Windows of 100 collisions (chunks of 1e4), a discard of exactly 1e4, frames at every fifth
// snapshot: small runs whose every output can be compared.
const std::string kScene = "--set run.discard=10000 --set run.discard_replacements=0 --set analysis.window=100 "
                           "--set output.frames=true --set output.frame_every=5 --set output.height=64 -q";

}  // namespace

TEST_CASE("continue: a finished run without checkpoints, extended with --continue, equals one longer run", "[cli]") {
    const fs::path a = scratch("plain-a"), b = scratch("plain-b");
    REQUIRE(impulse("run --events 30000 " + kScene + " --out " + a.string()).code == 0);
    // Every run that completes at the end of a whole window keeps its final state.
    REQUIRE(fs::exists(a / "final.bin"));
    REQUIRE(fs::exists(a / "run.id"));
    CHECK_FALSE(fs::exists(a / "checkpoint.bin"));
    const Result r = impulse("run --continue " + a.string() + " --events 50000");
    INFO(r.err);
    REQUIRE(r.code == 0);
    REQUIRE(impulse("run --events 50000 " + kScene + " --out " + b.string()).code == 0);
    CHECK(nlohmann::json::parse(slurp(a / "summary.json"))["events"] == 50000);
    // The summary (state_hash included), the CSVs, the PNG frames: byte for byte. The movie is
    // the earlier run's movie with the continued run's frames appended by stream copy, so its
    // H.264 stream restarts (a new key frame) at collision 30000 where the longer run's runs on:
    // the same frames at the same times and size, not the same bytes.
    same_files(a, b, {"movie.mp4"});
    for (const char* f : {"impulse.csv", "clusters.csv", "velocity.csv", "frames/frame_000000.png"}) {
        INFO(f);
        REQUIRE(fs::exists(b / f));
    }
    int starts_a = 0, starts_b = 0;
    const std::string frames = ffprobe_frames(b / "movie.mp4", &starts_b);
    CHECK(count_lines(frames) == 40);  // 4e4 measured collisions, a snapshot every 1000
    CHECK(ffprobe_frames(a / "movie.mp4", &starts_a) == frames);
    CHECK(starts_b == 1);
    CHECK(starts_a == 2);  // the continued run's part begins an encoding of its own
    CHECK_FALSE(fs::exists(a / "movie.part000.mp4"));  // the continued run's part, joined and removed
    // Continued once more, it still equals the longer run extended the same way.
    REQUIRE(impulse("run --continue " + a.string() + " --events 60000").code == 0);
    REQUIRE(impulse("run --continue " + b.string() + " --events 60000").code == 0);
    same_files(a, b, {"movie.mp4"});
    CHECK(ffprobe_frames(a / "movie.mp4") == ffprobe_frames(b / "movie.mp4"));
    CHECK(count_lines(ffprobe_frames(a / "movie.mp4")) == 50);
}

TEST_CASE("continue: a run with checkpoints that ends between two checkpoints continues too", "[cli]") {
    // Checkpoints every 2e4: the run of 3e4 ends half way to its second one.
    const fs::path a = scratch("off-a"), b = scratch("off-b");
    const std::string scene = kScene + " --checkpoint-every 20000";
    REQUIRE(impulse("run --events 30000 " + scene + " --out " + a.string()).code == 0);
    REQUIRE(fs::exists(a / "final.bin"));
    const Result r = impulse("run --continue " + a.string() + " --events 50000");
    INFO(r.err);
    REQUIRE(r.code == 0);
    REQUIRE(impulse("run --events 50000 " + scene + " --out " + b.string()).code == 0);
    // The movie parts split where each run took its checkpoints and ended (the continued run at
    // 2e4, 3e4 and 4e4, the longer one at 2e4 and 4e4): the joined movies have the same frames.
    std::vector<std::string> parts;
    for (const auto& [name, bytes] : contents(a))
        if (name.rfind("movie.part", 0) == 0) parts.push_back(name);
    for (const auto& [name, bytes] : contents(b))
        if (name.rfind("movie.part", 0) == 0) parts.push_back(name);
    parts.push_back("movie.mp4");
    same_files(a, b, parts);
    CHECK(ffprobe_frames(a / "movie.mp4") == ffprobe_frames(b / "movie.mp4"));
}

TEST_CASE("continue: a run that ends inside a window keeps no final state, and --continue says why", "[cli]") {
    const fs::path a = scratch("inside");
    // 30050 - 10000 measured collisions: the last window of 100 is cut short.
    REQUIRE(impulse("run --events 30050 " + kScene + " --set output.movie=false --out " + a.string()).code == 0);
    CHECK_FALSE(fs::exists(a / "final.bin"));
    CHECK_FALSE(fs::exists(a / "run.id"));
    const Result r = impulse("run --continue " + a.string() + " --events 40000");
    CHECK(r.code == 2);
    CHECK(count_lines(r.err) == 1);
    CHECK(r.err.find("whole analysis.window") != std::string::npos);
}

TEST_CASE("checkpoint: runs writing a trajectory, stopped and resumed, write the trajectory of one uninterrupted run", "[cli]") {
    // 2e5 collisions with checkpoints every 1e4 and a snapshot every 1e4: stopped 0.1 s after
    // its first checkpoint, a run has written frames past it, which the resumed run cuts away.
    const std::string scene = "--events 200000 --set run.discard=1000 --set run.discard_replacements=0 "
                              "--set analysis.window=100 --set output.snapshot_every=10000 --set output.movie=false "
                              "--checkpoint-every 10000 -q";
    struct Case {
        const char* trajectory;
        const char* signal;  // TERM: the files moved into place; KILL: left under their temporary names
    };
    for (const Case& c : {Case{"xyz", "TERM"}, Case{"vtp", "KILL"}, Case{"xyz", "KILL"}, Case{"vtp", "TERM"}}) {
        INFO(c.trajectory << " stopped by SIG" << c.signal);
        const fs::path cut = scratch(std::string("traj-cut-") + c.trajectory), whole = scratch("traj-whole");
        const std::string args = scene + " --trajectory " + c.trajectory;
        interrupted_run(args, cut, c.signal);
        const Result r = impulse("run --resume " + cut.string() + " -q");
        INFO(r.err);
        REQUIRE(r.code == 0);
        REQUIRE(impulse("run " + args + " --out " + whole.string()).code == 0);
        same_files(cut, whole);
        if (std::string(c.trajectory) == "xyz") {
            REQUIRE(fs::exists(whole / "trajectory.xyz"));
            CHECK(fs::file_size(whole / "trajectory.xyz") > 0);
        } else {
            REQUIRE(fs::exists(whole / "trajectory.pvd"));
            CHECK(fs::exists(whole / "trajectory" / "frame_000019.vtp"));  // a snapshot at each 1e4th collision: 20
            CHECK_FALSE(fs::exists(whole / "trajectory" / "frame_000020.vtp"));
        }
        CHECK_FALSE(fs::exists(cut / "trajectory.xyz.tmp"));
        CHECK_FALSE(fs::exists(cut / "trajectory.tmp"));
    }
}

TEST_CASE("checkpoint: a trajectory that is not the checkpoint's is refused in one line, the folder untouched", "[cli]") {
    const std::string args = "--events 400000 --set run.discard=1000 --set run.discard_replacements=0 "
                             "--set analysis.window=100 --set output.snapshot_every=10000 --set output.movie=false "
                             "--checkpoint-every 10000 -q --trajectory xyz";
    const fs::path run = scratch("traj-bad");
    interrupted_run(args, run, "KILL");
    REQUIRE(fs::exists(run / "trajectory.xyz.tmp"));
    // One byte of its first frame changed: not the frames the checkpoint says were written.
    std::string bytes = slurp(run / "trajectory.xyz.tmp");
    REQUIRE(bytes.size() > 10);
    bytes[5] = bytes[5] == '1' ? '2' : '1';
    std::ofstream(run / "trajectory.xyz.tmp", std::ios::binary | std::ios::trunc) << bytes;
    const auto before = contents(run);
    const Result r = impulse("run --resume " + run.string());
    CHECK(r.code == 2);
    CHECK(count_lines(r.err) == 1);
    CHECK(r.err.find("trajectory.xyz.tmp is missing or does not begin with the frames this run wrote") != std::string::npos);
    CHECK(contents(run) == before);
}

TEST_CASE("continue: a finished run with a .vtp trajectory, continued, equals one longer run", "[cli]") {
    const std::string scene = "--set run.discard=10000 --set run.discard_replacements=0 --set analysis.window=100 "
                              "--set output.movie=false --trajectory vtp -q";
    const fs::path a = scratch("vtp-a"), b = scratch("vtp-b");
    REQUIRE(impulse("run --events 30000 " + scene + " --out " + a.string()).code == 0);
    const Result r = impulse("run --continue " + a.string() + " --events 50000");
    INFO(r.err);
    REQUIRE(r.code == 0);
    REQUIRE(impulse("run --events 50000 " + scene + " --out " + b.string()).code == 0);
    same_files(a, b);
    CHECK(fs::exists(a / "trajectory" / "frame_000039.vtp"));
    CHECK(slurp(a / "trajectory.pvd").find("frame_000039.vtp") != std::string::npos);
}

TEST_CASE("checkpoint: one of an older format is refused in one line naming its format", "[cli]") {
    const fs::path run = scratch("old-format");
    interrupted_run("--events 100000000 --set run.discard=1000 --set run.discard_replacements=0 --set analysis.window=100 "
                    "--set output.movie=false --checkpoint-every 10000 -q",
                    run, "KILL");
    std::string bytes = slurp(run / "checkpoint.bin");
    // The magic (after its 8-byte length) made format 3's, and the file sealed again with its
    // 64-bit FNV-1a checksum, computed here: a well-formed checkpoint of the older format.
    const std::string now = "IMPULSE-CHECKPOINT-4\n", old = "IMPULSE-CHECKPOINT-3\n";
    REQUIRE(bytes.size() > 8 + now.size() + 8);
    REQUIRE(bytes.compare(8, now.size(), now) == 0);
    bytes.replace(8, old.size(), old);
    bytes.resize(bytes.size() - 8);
    std::uint64_t h = 1469598103934665603ull;
    for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
    bytes.append(reinterpret_cast<const char*>(&h), sizeof h);
    std::ofstream(run / "checkpoint.bin", std::ios::binary | std::ios::trunc) << bytes;
    const auto before = contents(run);
    const Result r = impulse("run --resume " + run.string());
    CHECK(r.code == 2);
    CHECK(count_lines(r.err) == 1);
    CHECK(r.err.find("a checkpoint of format 3, from another version of impulse (this one reads format 4)") !=
          std::string::npos);
    CHECK(contents(run) == before);
}
