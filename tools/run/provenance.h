// Where a run's results came from: the program (version and commit), the command line, when and
// on which machine. Written into summary.json (a "provenance" object) and as leading comment
// lines of scene.resolved.toml, which the scene reader skips: the resolved scene still reads
// back and reproduces the run.
#pragma once
#include <string>

#include "run/output.h"

namespace impulse::cli {

struct Provenance {
    std::string version;       // "0.1.0"
    std::string commit;        // git commit of the build, "-dirty" with uncommitted changes; "unknown" without git
    std::string command_line;  // argv, each argument shell-quoted where needed
    std::string start_time;    // when the command started, UTC, ISO 8601 ("2026-12-16T19:20:00Z")
    std::string host;          // gethostname()
    std::string cpu;           // /proc/cpuinfo's model name ("unknown" where there is none)
    unsigned threads = 0;      // hardware threads
};

// Called once by main() before anything else. Without it (a test that calls the run library
// directly) the command line is empty and the start time is the first call to provenance().
void record_invocation(int argc, const char* const* argv, const char* version);
const Provenance& provenance();

Json provenance_json();
// The same as TOML comment lines ("# ...\n"), printable ASCII only (other bytes become '?').
std::string provenance_comments();

}  // namespace impulse::cli
