// impulse bench memory [--out DIR] [--quick]: does the memory of a run grow with its length?
// Runs this binary as a child, `run` (movie and plots off, one checkpoint 1e5 collisions before
// the end) and a `live` session (`run N`, `stats`, `save`), for 1e6 and 1e8 collisions (--quick:
// 2e5 and 2e6), and prints each child's peak resident memory (getrusage ru_maxrss) and the size
// of its checkpoint, with the ratio of the long to the short run. The run's checkpoint.bin is
// removed when a run completes, so it is read while the run finishes its last 1e5 collisions.
// Figures go to stdout as a markdown table and to DIR/bench_memory.csv.
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli/commands.h"
#include "run/interrupt.h"
#include "run/output.h"

namespace fs = std::filesystem;

namespace impulse::cli {

namespace {

struct Child {
    long peak_kb = -1;
    int status = -1;
    std::uintmax_t checkpoint = 0;
    double seconds = 0;
};

// Runs `args` (argv[0] is this binary) with `input` on stdin; while it runs, keeps the largest
// size seen of `watch` (if given).
Child run_child(const std::vector<std::string>& args, const std::string& input, const fs::path& watch) {
    Child c;
    int in[2];
    if (pipe(in) != 0) return c;
    const auto t0 = std::chrono::steady_clock::now();
    std::cout.flush();  // else the child's copy of the buffer is written too
    std::fflush(nullptr);
    const pid_t pid = fork();
    if (pid < 0) return c;
    if (pid == 0) {
        dup2(in[0], 0);
        close(in[0]);
        close(in[1]);
        std::freopen("/dev/null", "w", stdout);
        std::vector<char*> argv;
        for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
        argv.push_back(nullptr);
        execv("/proc/self/exe", argv.data());
        _exit(127);
    }
    close(in[0]);
    if (!input.empty()) (void)!write(in[1], input.data(), input.size());
    close(in[1]);
    rusage ru{};
    bool forwarded = false;
    for (;;) {
        const pid_t r = wait4(pid, &c.status, WNOHANG, &ru);
        if (r == pid) break;
        // A signal to the bench reaches the child too (it stops as an interrupted run would), so
        // that no child outlives the bench.
        if (int sig = interrupt_signal(); sig && !forwarded) {
            kill(pid, sig);
            forwarded = true;
        }
        std::error_code ec;
        if (!watch.empty() && fs::exists(watch, ec)) c.checkpoint = std::max(c.checkpoint, fs::file_size(watch, ec));
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    c.peak_kb = ru.ru_maxrss;
    return c;
}

}  // namespace

int bench_memory(const fs::path& out, bool quick) {
    const std::vector<std::int64_t> lengths = quick ? std::vector<std::int64_t>{200000, 2000000}
                                                    : std::vector<std::int64_t>{1000000, 100000000};
    if (auto err = make_output_dir(out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    install_interrupt_handlers();
    // The children's run folders, removed however the bench ends (an exception, a signal).
    struct Scratch {
        fs::path dir;
        ~Scratch() {
            std::error_code ec;
            fs::remove_all(dir, ec);
        }
    } work{fs::temp_directory_path() / ("impulse-bench-memory-" + std::to_string(getpid()))};
    fs::create_directories(work.dir);
    // Written whole at the end (atomically): a stopped bench leaves no part of a table.
    std::ostringstream csv;
    csv << "case,collisions,peak_rss_kb,checkpoint_bytes,seconds\n";
    std::cout << "| case | collisions | peak RSS (MB) | checkpoint (bytes) | seconds |\n|---|---|---|---|---|\n";
    const auto t0 = std::chrono::steady_clock::now();
    struct Row {
        std::string name;
        std::int64_t n;
        Child c;
    };
    std::vector<Row> rows;
    for (const std::string kind : {"run", "live"}) {
        for (std::int64_t n : lengths) {
            const fs::path dir = work.dir / (kind + "-" + std::to_string(n));
            Child c;
            if (kind == "run") {
                // The discard (until the disks are replaced once) comes on top of n.
                c = run_child({"impulse", "run", "-q", "--set", "output.movie=false", "--set", "output.plots=false",
                               "--set", "run.discard=150000", "--set", "run.discard_replacements=0", "--events",
                               std::to_string(n + 150000), "--checkpoint-every", std::to_string(n + 50000), "--out",
                               dir.string()},
                              "", dir / "checkpoint.bin");
            } else {
                fs::create_directories(dir);
                const fs::path save = dir / "live.checkpoint";
                c = run_child({"impulse", "live", "-q", "--out", dir.string()},
                              "run " + std::to_string(n) + "\nstats\nsave " + save.string() + "\nquit\n", {});
                std::error_code ec;
                c.checkpoint = fs::exists(save, ec) ? fs::file_size(save, ec) : 0;
            }
            const bool ok = WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0;
            std::cout << "| " << kind << (ok ? "" : " (failed)") << " | " << n << " | " << fmt("%.1f", static_cast<double>(c.peak_kb) / 1024.0)
                      << " | " << c.checkpoint << " | " << fmt("%.1f", c.seconds) << " |" << std::endl;
            csv << kind << "," << n << "," << c.peak_kb << "," << c.checkpoint << "," << c.seconds << "\n";
            rows.push_back({kind, n, c});
            if (int sig = interrupt_signal()) {
                std::cerr << "impulse: bench memory interrupted; bench_memory.csv not written\n";
                return 128 + sig;
            }
        }
    }
    write_file_atomic(out / "bench_memory.csv", csv.str());
    std::cout << "\n";
    for (std::size_t k = 0; k + 1 < rows.size(); k += 2) {
        const Child &a = rows[k].c, &b = rows[k + 1].c;
        std::cout << rows[k].name << ": " << rows[k + 1].n << " against " << rows[k].n
                  << " collisions: peak RSS x" << fmt("%.3f", static_cast<double>(b.peak_kb) / static_cast<double>(a.peak_kb))
                  << ", checkpoint x"
                  << fmt("%.3f", a.checkpoint ? static_cast<double>(b.checkpoint) / static_cast<double>(a.checkpoint) : 0.0)
                  << "\n";
    }
    std::cout << "bench memory took " << fmt("%.0f", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count())
              << " s\n";
    return 0;
}

}  // namespace impulse::cli
