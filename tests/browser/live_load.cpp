// Load on a running `impulse live --serve` over loopback: idle sockets that hold connections
// open (connected and silent, a request cut off half-way, a keep-alive left idle after one
// answer), reopened as soon as the server closes them, and polling clients that ask for a frame
// and the statistics, then sleep. Bounded in count and time; it stops by itself.
//
//   live_load PORT [--idle N] [--clients N] [--pause-ms MS] [--warmup S] [--seconds S]
//                  [--p95-max SECONDS] [--rate-min FRACTION]
//       measures the engine's rate unloaded (before and after), then under the load; fails
//       (exit 1) when the p95 of /api/stats exceeds --p95-max, the loaded rate falls below
//       --rate-min of the unloaded one, or any request fails. Prints every figure either way.
//   live_load PORT --soak S --pid PID [--rate-cap N] [--reset-every S] [--sample S] [--warmup S] [--rss-max-growth MB]
//       the same load for S seconds, the statistics reset every --reset-every seconds (so what
//       the statistics hold stays bounded and any growth is the server's), RSS of PID sampled;
//       fails when RSS after the warm-up grows by more than --rss-max-growth MiB.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <httplib.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <regex>
#include <string>
#include <thread>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

int port = 0;

// "event" from /api/stats, or -1.
long long event_of(const std::string& body) {
    static const std::regex re("\"event\": ([0-9]+)");
    std::smatch m;
    return std::regex_search(body, m, re) ? std::stoll(m[1]) : -1;
}

long long ask_event() {
    httplib::Client c("127.0.0.1", port);
    c.set_connection_timeout(10);
    c.set_read_timeout(10);
    auto r = c.Get("/api/stats");
    return r && r->status == 200 ? event_of(r->body) : -1;
}

// Collisions per second over `s` seconds, from /api/progress (the engine's event counter as
// the simulation thread publishes it; it never waits for the simulation).
long long progress_event() {
    httplib::Client c("127.0.0.1", port);
    c.set_connection_timeout(10);
    c.set_read_timeout(10);
    auto r = c.Get("/api/progress");
    return r && r->status == 200 ? event_of(r->body) : -1;
}

double rate_over(double s) {
    const long long e0 = progress_event();
    const auto t0 = Clock::now();
    std::this_thread::sleep_for(std::chrono::duration<double>(s));
    const long long e1 = progress_event();
    const auto t1 = Clock::now();
    if (e0 < 0 || e1 < 0) return -1;
    return static_cast<double>(e1 - e0) / std::chrono::duration<double>(t1 - t0).count();
}

int connect_socket() {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
        ::close(fd);
        return -1;
    }
    return fd;
}

// Keeps `n` idle connections open until `stop`: kind 0 connected and silent, kind 1 half a
// request, kind 2 a keep-alive request answered and then nothing. A connection the server
// closed is opened again at once. Counts the reopenings.
void idle_sockets(int n, const std::atomic<bool>& stop, std::atomic<long>& reopened) {
    std::vector<int> fds(n, -1);
    auto open = [&](int k) {
        const int fd = connect_socket();
        if (fd < 0) return;
        const int kind = k % 3;
        if (kind == 1) {
            const char* half = "GET /api/stats HTTP/1.1\r\nHost: 127.0.0.1\r\n";
            if (::send(fd, half, std::strlen(half), MSG_NOSIGNAL) < 0) {}
        } else if (kind == 2) {
            const char* full = "GET /api/stats HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: keep-alive\r\n\r\n";
            if (::send(fd, full, std::strlen(full), MSG_NOSIGNAL) < 0) {}
        }
        fds[k] = fd;
    };
    for (int k = 0; k < n; ++k) open(k);
    char buf[65536];
    while (!stop) {
        std::vector<pollfd> p;
        for (int k = 0; k < n; ++k) p.push_back({fds[k], POLLIN, 0});
        ::poll(p.data(), p.size(), 50);
        for (int k = 0; k < n; ++k) {
            if (fds[k] < 0) {
                open(k);
                continue;
            }
            if (p[k].revents & (POLLIN | POLLHUP | POLLERR)) {
                // Kind 2 reads its answer and stays idle; end of file means the server closed it.
                const ssize_t got = ::recv(fds[k], buf, sizeof buf, MSG_DONTWAIT);
                if (got <= 0) {
                    ::close(fds[k]);
                    fds[k] = -1;
                    ++reopened;
                    open(k);
                }
            }
        }
    }
    for (int fd : fds)
        if (fd >= 0) ::close(fd);
}

struct Polling {
    std::mutex m;
    std::vector<double> stats_s;  // latency of each /api/stats in the measured window
    std::vector<double> frame_s;  // and of each /frame.png
    long frames = 0, failures = 0;
    std::string first_failure;
};

// One client: a frame, the statistics, a pause; even clients keep their connection alive, odd
// ones connect anew for every request (curl in a loop).
void poll_client(int id, int pause_ms, Clock::time_point measure_from, const std::atomic<bool>& stop, Polling& out) {
    auto client = std::make_unique<httplib::Client>("127.0.0.1", port);
    auto setup = [](httplib::Client& c, bool keep) {
        c.set_connection_timeout(10);
        c.set_read_timeout(10);
        c.set_keep_alive(keep);
    };
    setup(*client, id % 2 == 0);
    while (!stop) {
        if (id % 2) {
            client = std::make_unique<httplib::Client>("127.0.0.1", port);
            setup(*client, false);
        }
        const auto tf = Clock::now();
        auto f = client->Get("/frame.png");
        const double took_frame = seconds_since(tf);
        const auto t = Clock::now();
        auto s = client->Get("/api/stats");
        const double took = seconds_since(t);
        const bool measured = t >= measure_from;
        {
        std::lock_guard<std::mutex> lock(out.m);
        if (!f || f->status != 200 || f->body.compare(0, 4, "\x89PNG") != 0) {
            if (measured && out.failures++ == 0)
                out.first_failure = f ? "frame: status " + std::to_string(f->status) : "frame: " + httplib::to_string(f.error());
        } else if (measured) {
            ++out.frames;
            out.frame_s.push_back(took_frame);
        }
        if (!s || s->status != 200 || event_of(s->body) < 0) {
            if (measured && out.failures++ == 0)
                out.first_failure = s ? "stats: status " + std::to_string(s->status) : "stats: " + httplib::to_string(s.error());
        } else if (measured) {
            out.stats_s.push_back(took);
        }
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(pause_ms));
    }
}

double quantile(std::vector<double> v, double q) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

long rss_kib(int pid) {
    std::ifstream f("/proc/" + std::to_string(pid) + "/status");
    for (std::string line; std::getline(f, line);)
        if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
    return -1;
}

bool post(const std::string& body) {
    httplib::Client c("127.0.0.1", port);
    c.set_connection_timeout(10);
    c.set_read_timeout(10);
    auto r = c.Post("/api/command", body, "application/json");
    return r && r->status == 200;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: live_load PORT [options] (see the source)\n");
        return 2;
    }
    port = std::atoi(argv[1]);
    int idle = 16, clients = 50, pause_ms = 100, pid = 0;
    double rate_cap = 0;
    double warmup = 3, seconds = 10, p95_max = 0.5, rate_min = 0.5, soak = 0, reset_every = 5, sample = 10,
           rss_max_growth = 8;
    for (int k = 2; k + 1 < argc; k += 2) {
        const std::string o = argv[k];
        const double v = std::atof(argv[k + 1]);
        if (o == "--idle") idle = static_cast<int>(v);
        else if (o == "--clients") clients = static_cast<int>(v);
        else if (o == "--pause-ms") pause_ms = static_cast<int>(v);
        else if (o == "--warmup") warmup = v;
        else if (o == "--seconds") seconds = v;
        else if (o == "--p95-max") p95_max = v;
        else if (o == "--rate-min") rate_min = v;
        else if (o == "--soak") soak = v;
        else if (o == "--pid") pid = static_cast<int>(v);
        else if (o == "--reset-every") reset_every = v;
        else if (o == "--sample") sample = v;
        else if (o == "--rss-max-growth") rss_max_growth = v;
        else if (o == "--rate-cap") rate_cap = v;
        else {
            std::fprintf(stderr, "live_load: unknown option %s\n", o.c_str());
            return 2;
        }
    }
    if (ask_event() < 0) {
        std::fprintf(stderr, "live_load: no server on port %d\n", port);
        return 1;
    }
    const bool soaking = soak > 0;
    if (soaking && rate_cap > 0 && !post("{\"command\":\"rate\",\"value\":" + std::to_string(rate_cap) + "}")) {
        std::fprintf(stderr, "live_load: the rate cap was refused\n");
        return 1;
    }
    const double unloaded_before = soaking ? 0 : rate_over(3);

    std::atomic<bool> stop{false};
    std::atomic<long> reopened{0};
    Polling polled;
    const auto t0 = Clock::now();
    const auto measure_from = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(warmup));
    std::vector<std::thread> threads;
    threads.emplace_back([&] { idle_sockets(idle, stop, reopened); });
    for (int k = 0; k < clients; ++k)
        threads.emplace_back([&, k] { poll_client(k, pause_ms, measure_from, stop, polled); });

    int code = 0;
    if (!soaking) {
        std::this_thread::sleep_until(measure_from);
        const double loaded = rate_over(seconds);
        stop = true;
        for (auto& t : threads) t.join();
        const double unloaded_after = rate_over(2);
        const double unloaded = 0.5 * (unloaded_before + unloaded_after);
        const double p50 = quantile(polled.stats_s, 0.5), p95 = quantile(polled.stats_s, 0.95),
                     mx = quantile(polled.stats_s, 1.0);
        std::printf("live_load: %d idle sockets (reopened %ld times), %d clients polling frame + stats every %d ms, %.0f s measured after %.0f s warm-up\n",
                    idle, reopened.load(), clients, pause_ms, seconds, warmup);
        std::printf("live_load: /api/stats answers %zu, p50 %.3f s, p95 %.3f s, max %.3f s (bound p95 < %.2f s); frames %ld; failures %ld%s%s\n",
                    polled.stats_s.size(), p50, p95, mx, p95_max, polled.frames, polled.failures,
                    polled.failures ? ", first: " : "", polled.first_failure.c_str());
        std::printf("live_load: /frame.png p50 %.3f s, p95 %.3f s, max %.3f s\n", quantile(polled.frame_s, 0.5),
                    quantile(polled.frame_s, 0.95), quantile(polled.frame_s, 1.0));
        std::printf("live_load: engine %.4g collisions/s under load, unloaded %.4g before and %.4g after (bound: at least %.2f of their mean)\n",
                    loaded, unloaded_before, unloaded_after, rate_min);
        if (polled.stats_s.empty() || p95 >= p95_max) code = 1;
        if (polled.failures > 0) code = 1;
        if (!(loaded >= rate_min * unloaded)) code = 1;
        if (code) std::printf("live_load: FAILED\n");
        return code;
    }

    // Soak: RSS sampled, statistics reset now and then.
    std::printf("live_load: soak %.0f s, %d idle sockets, %d clients every %d ms, reset every %.0f s; RSS of %d:\n",
                soak, idle, clients, pause_ms, reset_every, pid);
    std::printf("  t_s  rss_mib\n");
    auto last_reset = Clock::now();
    double next_sample = 0;
    long base = -1, peak_after = 0;
    std::vector<std::pair<double, long>> series;
    while (seconds_since(t0) < soak) {
        if (seconds_since(last_reset) >= reset_every) {
            if (!post("{\"command\":\"reset\"}")) {
                std::lock_guard<std::mutex> lock(polled.m);
                if (polled.failures++ == 0) polled.first_failure = "reset refused";
            }
            last_reset = Clock::now();
        }
        if (seconds_since(t0) >= next_sample) {
            const long r = rss_kib(pid);
            if (r < 0) {
                std::printf("live_load: the server is gone\n");
                code = 1;
                break;
            }
            const double t = seconds_since(t0);
            series.emplace_back(t, r);
            std::printf("  %4.0f  %.1f\n", t, static_cast<double>(r) / 1024.0);
            std::fflush(stdout);
            if (t >= warmup && base < 0) base = r;
            if (base >= 0) peak_after = std::max(peak_after, r);
            next_sample += sample;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    stop = true;
    for (auto& t : threads) t.join();
    const double growth = base < 0 ? 0 : static_cast<double>(peak_after - base) / 1024.0;
    std::printf("live_load: RSS %.1f MiB after the %.0f s warm-up, at most %.1f MiB after (growth %.1f MiB, bound %.1f); "
                "/api/stats answers %zu, p95 %.3f s; failures %ld%s%s\n",
                static_cast<double>(base) / 1024.0, warmup, static_cast<double>(peak_after) / 1024.0, growth,
                rss_max_growth, polled.stats_s.size(), quantile(polled.stats_s, 0.95), polled.failures,
                polled.failures ? ", first: " : "", polled.first_failure.c_str());
    if (growth > rss_max_growth || polled.failures > 0) code = 1;
    if (code) std::printf("live_load: FAILED\n");
    return code;
}
