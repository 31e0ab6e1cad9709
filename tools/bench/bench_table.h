// Benchmark helpers: medians of repeated timings, the machine they ran on, and CSV/markdown
// output.
#pragma once
#include <algorithm>
#include <fstream>
#include <string>
#include <thread>
#include <time.h>
#include <vector>

namespace impulse::cli {

// Seconds of CPU time the calling thread has used (the benches' steadier clock on a loaded
// machine: time spent waiting for a core is not counted).
inline double thread_cpu_seconds() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

inline double median(std::vector<double> v) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

inline std::string machine_description() {
    std::ifstream in("/proc/cpuinfo");
    std::string line, model = "unknown CPU";
    while (std::getline(in, line))
        if (line.rfind("model name", 0) == 0) {
            model = line.substr(line.find(':') + 2);
            break;
        }
    return model + ", " + std::to_string(std::thread::hardware_concurrency()) + " cores";
}

}  // namespace impulse::cli
