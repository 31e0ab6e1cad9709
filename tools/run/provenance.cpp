#include "run/provenance.h"

#include <unistd.h>

#include <chrono>
#include <ctime>
#include <fstream>
#include <mutex>
#include <thread>

#include "impulse_commit.h"  // IMPULSE_COMMIT, written at build time (cmake/commit.cmake)

namespace impulse::cli {

namespace {

std::mutex g_mutex;
Provenance g_provenance;
bool g_recorded = false;

// Quoted for a POSIX shell only where needed, so the line can be pasted back.
std::string shell_quoted(const std::string& a) {
    if (!a.empty() && a.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789"
                                          "-_./=,:+@%") == std::string::npos)
        return a;
    std::string q = "'";
    for (char c : a) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

std::string utc_now() {
    const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    std::tm tm{};
    gmtime_r(&t, &tm);
    char b[32];
    std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return b;
}

std::string cpu_model() {
    std::ifstream in("/proc/cpuinfo");
    for (std::string line; std::getline(in, line);)
        if (line.rfind("model name", 0) == 0)
            if (const auto c = line.find(':'); c != std::string::npos) {
                const auto b = line.find_first_not_of(' ', c + 1);
                return b == std::string::npos ? "unknown" : line.substr(b);
            }
    return "unknown";
}

void fill(Provenance& p, const char* version) {
    p.version = version ? version : "dev";
    p.commit = IMPULSE_COMMIT;
    p.start_time = utc_now();
    char host[256] = {};
    p.host = gethostname(host, sizeof host - 1) == 0 ? host : "unknown";
    p.cpu = cpu_model();
    p.threads = std::thread::hardware_concurrency();
}

// A TOML comment holds no control characters; non-ASCII is kept out too (it would have to be
// valid UTF-8), as summary.json has the exact text.
std::string comment_safe(const std::string& s) {
    std::string o;
    for (char c : s) o += (c >= 0x20 && c < 0x7f) ? c : '?';
    return o;
}

}  // namespace

void record_invocation(int argc, const char* const* argv, const char* version) {
    std::lock_guard<std::mutex> lock(g_mutex);
    fill(g_provenance, version);
    g_provenance.command_line.clear();
    for (int k = 0; k < argc; ++k) g_provenance.command_line += (k ? " " : "") + shell_quoted(argv[k]);
    g_recorded = true;
}

const Provenance& provenance() {
    std::lock_guard<std::mutex> lock(g_mutex);
    if (!g_recorded) {
        fill(g_provenance, nullptr);
        g_recorded = true;
    }
    return g_provenance;
}

Json provenance_json() {
    const Provenance& p = provenance();
    Json j;
    j.add("version", p.version)
        .add("commit", p.commit)
        .add("command_line", p.command_line)
        .add("start_time", p.start_time)
        .add("host", p.host)
        .add("cpu", p.cpu)
        .add("threads", static_cast<std::int64_t>(p.threads));
    return j;
}

std::string provenance_comments() {
    const Provenance& p = provenance();
    return "# impulse " + comment_safe(p.version) + ", commit " + comment_safe(p.commit) + "\n# command: " +
           comment_safe(p.command_line) + "\n# started " + p.start_time + " on " + comment_safe(p.host) + ", " +
           comment_safe(p.cpu) + " (" + std::to_string(p.threads) + " threads)\n";
}

}  // namespace impulse::cli
