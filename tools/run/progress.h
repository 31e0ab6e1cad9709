// A one-line progress report on stderr (only when stderr is a terminal and not --quiet):
// events done, collisions per second, simulated time, ETA. Redrawn at most 4 times a second.
#pragma once
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace impulse::cli {

class Progress {
public:
    Progress(bool enabled, std::string label, std::int64_t total)
        : on_(enabled), label_(std::move(label)), total_(total),
          start_(std::chrono::steady_clock::now()) {}
    ~Progress() { finish(); }

    void update(std::int64_t done, double sim_time) {
        if (!on_) return;
        const auto now = std::chrono::steady_clock::now();
        if (now - last_ < std::chrono::milliseconds(250) && done < total_) return;
        last_ = now;
        const double s = std::chrono::duration<double>(now - start_).count();
        const double rate = s > 0 ? static_cast<double>(done) / s : 0;
        const double eta = rate > 0 ? static_cast<double>(total_ - done) / rate : 0;
        std::fprintf(stderr, "\r%s %6.2fM/%.2fM events  %5.2fM/s  t = %-10.4g ETA %3d:%02d ",
                     label_.c_str(), static_cast<double>(done) / 1e6,
                     static_cast<double>(total_) / 1e6, rate / 1e6, sim_time,
                     static_cast<int>(eta) / 60, static_cast<int>(eta) % 60);
        drawn_ = true;
    }
    void finish() {
        if (on_ && drawn_) std::fputc('\n', stderr);
        drawn_ = false;
    }

private:
    bool on_;
    std::string label_;
    std::int64_t total_;
    std::chrono::steady_clock::time_point start_, last_{};
    bool drawn_ = false;
};

}  // namespace impulse::cli
