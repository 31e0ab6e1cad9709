#include <arpa/inet.h>
#include <cerrno>
#include "live_server.h"

#include <httplib.h>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <iostream>
#include <mutex>
#include <thread>

#include "live_page.h"

namespace impulse::cli {

std::vector<std::pair<std::string, JsonValue>> parse_flat_json(const std::string& body) {
    std::vector<std::pair<std::string, JsonValue>> out;
    std::size_t i = 0;
    auto ws = [&] {
        while (i < body.size() && std::isspace(static_cast<unsigned char>(body[i]))) ++i;
    };
    auto fail = [&](const std::string& why) -> void {
        throw std::runtime_error("malformed JSON at byte " + std::to_string(i) + ": " + why);
    };
    auto string = [&] {
        if (i >= body.size() || body[i] != '"') fail("expected a string");
        ++i;
        std::string s;
        while (i < body.size() && body[i] != '"') {
            if (body[i] == '\\') {
                if (++i >= body.size()) fail("unterminated escape");
                const char c = body[i];
                if (c == 'n') s += '\n';
                else if (c == 't') s += '\t';
                else if (c == '"' || c == '\\' || c == '/') s += c;
                else fail("unsupported escape");
            } else if (static_cast<unsigned char>(body[i]) < 0x20) {
                fail("control character in a string");
            } else {
                s += body[i];
            }
            ++i;
        }
        if (i >= body.size()) fail("unterminated string");
        ++i;
        return s;
    };
    ws();
    if (i >= body.size() || body[i] != '{') fail("expected an object");
    ++i;
    ws();
    if (i < body.size() && body[i] == '}') {
        ++i;
    } else {
        while (true) {
            ws();
            std::string key = string();
            ws();
            if (i >= body.size() || body[i] != ':') fail("expected ':'");
            ++i;
            ws();
            JsonValue v;
            if (i < body.size() && body[i] == '"') {
                v.text = string();
            } else if (body.compare(i, 4, "true") == 0 || body.compare(i, 5, "false") == 0) {
                v.kind = JsonValue::Kind::Bool;
                v.number = body[i] == 't' ? 1 : 0;
                i += body[i] == 't' ? 4 : 5;
            } else {
                const char* b = body.c_str() + i;
                char* e = nullptr;
                v.number = std::strtod(b, &e);
                if (e == b || !std::isfinite(v.number)) fail("expected a string, number or boolean");
                v.kind = JsonValue::Kind::Number;
                v.text.assign(b, static_cast<std::size_t>(e - b));
                i += static_cast<std::size_t>(e - b);
            }
            out.emplace_back(std::move(key), std::move(v));
            ws();
            if (i < body.size() && body[i] == ',') {
                ++i;
                continue;
            }
            if (i < body.size() && body[i] == '}') {
                ++i;
                break;
            }
            fail("expected ',' or '}'");
        }
    }
    ws();
    if (i != body.size()) fail("text after the object");
    return out;
}

namespace {

struct HttpError : std::runtime_error {
    HttpError(int s, const std::string& m) : std::runtime_error(m), status(s) {}
    int status;
};

std::string json_reply(bool ok, const std::string& text) {
    return std::string("{\"ok\": ") + (ok ? "true" : "false") + ", \"" + (ok ? "message" : "error") +
           "\": " + json_quote(text) + "}";
}

// Jobs for the simulation thread: handlers queue them and wait; the loop runs them between
// chunks of collisions.
class JobQueue {
public:
    // Jobs must capture by value what they use from their handler: a handler that gave up
    // waiting has returned by the time its job runs.
    template <class F>
    auto submit(F&& f) {
        using R = decltype(f());
        auto task = std::make_shared<std::packaged_task<R()>>(std::forward<F>(f));
        auto fut = task->get_future();
        {
            std::lock_guard<std::mutex> lock(m_);
            // Closed: the task is dropped unrun, so its future reports broken_promise at once.
            if (!closed_) jobs_.push_back([task] { (*task)(); });
        }
        cv_.notify_one();
        return fut;
    }
    // No more jobs run: queued ones are dropped (their waiters get broken_promise, answered 503).
    void close() {
        std::deque<std::function<void()>> dropped;
        {
            std::lock_guard<std::mutex> lock(m_);
            closed_ = true;
            dropped.swap(jobs_);
        }
    }
    // Runs every queued job; waits up to `wait` for one when there is none.
    void drain(std::chrono::milliseconds wait) {
        std::deque<std::function<void()>> now;
        {
            std::unique_lock<std::mutex> lock(m_);
            if (jobs_.empty() && wait.count() > 0) cv_.wait_for(lock, wait);
            now.swap(jobs_);
        }
        for (auto& j : now) j();
    }

private:
    std::mutex m_;
    std::condition_variable cv_;
    std::deque<std::function<void()>> jobs_;
    bool closed_ = false;
};

}  // namespace

std::string parse_serve_address(const std::string& address, std::string& host, int& port) {
    host = "127.0.0.1";
    port = 8765;
    if (address.empty()) return {};
    const std::string shown = address.size() > 100 ? address.substr(0, 100) + "..." : address;
    const auto colon = address.rfind(':');
    const bool v6 = address.front() == '[';
    std::string h = colon == std::string::npos ? address : address.substr(0, colon);
    const std::string p = colon == std::string::npos ? "" : address.substr(colon + 1);
    if (v6) {
        if (h.size() < 2 || h.back() != ']') return "--serve " + shown + ": expected HOST:PORT ([ADDRESS]:PORT for IPv6)";
        h = h.substr(1, h.size() - 2);
    }
    if (!h.empty()) {
        // A numeric address must be one (999.1.1.1 is not); a name is letters, digits, '-' and '.'.
        unsigned char buf[sizeof(struct in6_addr)];
        const bool numeric_v4 = h.find_first_not_of("0123456789.") == std::string::npos;
        const bool ok = v6 ? inet_pton(AF_INET6, h.c_str(), buf) == 1
                        : numeric_v4 ? inet_pton(AF_INET, h.c_str(), buf) == 1
                                     : h.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-.") ==
                                               std::string::npos && h.size() <= 253;
        if (!ok) return "--serve " + shown + ": '" + h.substr(0, 100) + "' is not an IP address or a host name";
        host = h;
    }
    if (!p.empty() || colon != std::string::npos) {
        char* e = nullptr;
        errno = 0;
        const long v = std::strtol(p.c_str(), &e, 10);
        if (p.empty() || *e || errno || v < 1 || v > 65535)
            return "--serve " + shown + ": the port must be a number in [1, 65535]";
        port = static_cast<int>(v);
    }
    return {};
}

int serve_live(LiveSession& session, const std::string& address, const fs::path& out, bool quiet) {
    std::string host;
    int port = 0;
    if (auto err = parse_serve_address(address, host, port); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    JobQueue jobs;
    bool running = true, quit = false;  // simulation thread only
    double rate_cap = 0;                // collisions per second, 0: as fast as it goes
    std::vector<std::pair<double, double>> flow_history;
    std::string failure;

    httplib::Server svr;
    svr.set_payload_max_length(4096);  // larger bodies get 413 from httplib
    auto wait = [](auto fut) {
        if (fut.wait_for(std::chrono::seconds(20)) != std::future_status::ready)
            throw HttpError(503, "the simulation did not answer in time");
        try {
            return fut.get();
        } catch (const std::future_error&) {
            throw HttpError(503, "the simulation is stopping");
        }
    };
    svr.Get("/", [](const httplib::Request&, httplib::Response& res) { res.set_content(kLivePage, "text/html; charset=utf-8"); });
    svr.Get("/frame.png", [&](const httplib::Request&, httplib::Response& res) {
        try {
            const std::string png = wait(jobs.submit([&session] { return session.frame_png(); }));
            res.set_header("Cache-Control", "no-store");
            res.set_content(png, "image/png");
        } catch (const HttpError& e) {
            res.status = e.status;
            res.set_content(json_reply(false, e.what()), "application/json");
        } catch (const std::exception& e) {
            res.status = 500;
            res.set_content(json_reply(false, e.what()), "application/json");
        }
    });
    svr.Get("/api/stats", [&](const httplib::Request&, httplib::Response& res) {
        try {
            std::string j = wait(jobs.submit([&session, &running, &rate_cap, &flow_history] {
                std::string s = session.stats_json();
                s.pop_back();  // the closing brace: the server's own fields follow
                s += ", \"running\": " + std::string(running ? "true" : "false") +
                     ", \"rate_cap\": " + format_double(rate_cap) + ", \"flow_history\": [";
                for (std::size_t k = 0; k < flow_history.size(); ++k)
                    s += (k ? ", [" : "[") + format_double(flow_history[k].first) + ", " +
                         (std::isfinite(flow_history[k].second) ? format_double(flow_history[k].second) : "null") + "]";
                return s + "]}";
            }));
            res.set_header("Cache-Control", "no-store");
            res.set_content(j, "application/json");
        } catch (const HttpError& e) {
            res.status = e.status;
            res.set_content(json_reply(false, e.what()), "application/json");
        } catch (const std::exception& e) {
            res.status = 500;
            res.set_content(json_reply(false, e.what()), "application/json");
        }
    });
    svr.Post("/api/command", [&](const httplib::Request& req, httplib::Response& res) {
        try {
            std::vector<std::pair<std::string, JsonValue>> fields;
            try {
                fields = parse_flat_json(req.body);
            } catch (const std::exception& e) {
                throw HttpError(400, e.what());
            }
            auto field = [&](const char* name) -> const JsonValue* {
                for (const auto& [k, v] : fields)
                    if (k == name) return &v;
                return nullptr;
            };
            for (const auto& [k, v] : fields)
                if (k != "command" && k != "key" && k != "value" && k != "file")
                    throw HttpError(400, "unknown field '" + k + "' (command, key, value, file)");
            const JsonValue* c = field("command");
            if (!c || c->kind != JsonValue::Kind::String) throw HttpError(400, "missing \"command\" (a string)");
            const std::string cmd = c->text;
            auto number = [&](const char* name) {
                const JsonValue* v = field(name);
                if (!v || v->kind != JsonValue::Kind::Number)
                    throw HttpError(400, cmd + ": \"" + name + "\" must be a number");
                return v->number;
            };
            std::string message;
            if (cmd == "set") {
                const JsonValue* k = field("key");
                if (!k || k->kind != JsonValue::Kind::String) throw HttpError(400, "set: \"key\" must be a string");
                const double v = number("value");
                const std::string line = "set " + k->text + " " + format_double(v);
                message = wait(jobs.submit([&session, &flow_history, line]() -> std::string {
                    std::string reply;
                    try {
                        session.execute(line, reply);
                        flow_history.clear();
                    } catch (const std::exception& e) {
                        return std::string("!") + e.what();
                    }
                    return reply;
                }));
                if (!message.empty() && message[0] == '!') throw HttpError(400, message.substr(1));
            } else if (cmd == "rate") {
                const double v = number("value");
                if (!(v >= 0 && v <= 1e9)) throw HttpError(400, "rate: collisions per second in [0, 1e9] (0: no cap)");
                wait(jobs.submit([&rate_cap, v] { rate_cap = v; }));
                message = "rate cap " + format_double(v) + " collisions/s";
            } else if (cmd == "run" || cmd == "pause") {
                const bool r = cmd == "run";
                wait(jobs.submit([&running, r] { running = r; }));
                message = r ? "running" : "paused";
            } else if (cmd == "reset" || cmd == "save" || cmd == "frame") {
                std::string file;
                if (const JsonValue* f = field("file")) {
                    if (f->kind != JsonValue::Kind::String || f->text.empty() ||
                        f->text.find_first_of("/\\") != std::string::npos || f->text[0] == '.')
                        throw HttpError(400, cmd + ": \"file\" must be a plain file name (it is written in the live folder)");
                    file = f->text;
                }
                message = wait(jobs.submit([&session, out, cmd, file]() -> std::string {
                    const std::string stamp = std::to_string(session.event());
                    std::string line = cmd;
                    if (cmd == "save") line += " " + (out / (file.empty() ? "checkpoint-" + stamp + ".live" : file)).string();
                    if (cmd == "frame") line += " " + (out / (file.empty() ? "frame-" + stamp + ".png" : file)).string();
                    std::string reply;
                    try {
                        session.execute(line, reply);
                    } catch (const std::exception& e) {
                        return std::string("!") + e.what();
                    }
                    return reply;
                }));
                if (!message.empty() && message[0] == '!') throw HttpError(400, message.substr(1));
            } else if (cmd == "quit") {
                wait(jobs.submit([&quit] { quit = true; }));
                message = "stopping";
            } else {
                throw HttpError(400, "unknown command '" + cmd + "' (run, pause, set, rate, reset, save, frame, quit)");
            }
            while (!message.empty() && message.back() == '\n') message.pop_back();
            res.set_content(json_reply(true, message), "application/json");
        } catch (const HttpError& e) {
            res.status = e.status;
            res.set_content(json_reply(false, e.what()), "application/json");
        }
    });
    svr.set_error_handler([](const httplib::Request&, httplib::Response& res) {
        if (res.body.empty()) {
            const std::string what = res.status == 404   ? "no such page (/, /frame.png, /api/stats, /api/command)"
                                     : res.status == 413 ? "request body too large (at most 4096 bytes)"
                                                         : "bad request";
            res.set_content(json_reply(false, what), "application/json");
        }
    });
    if (!svr.bind_to_port(host.c_str(), port)) {
        std::cerr << "impulse: cannot listen on " << host << ":" << port << " (in use, or not an address of this machine)\n";
        return 1;
    }
    std::thread server([&] { svr.listen_after_bind(); });
    // stop() does nothing until the server has started listening: wait for that first, so an
    // early quit or signal cannot leave join() waiting for ever.
    for (int k = 0; k < 5000 && !svr.is_running(); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    if (!quiet) std::cout << "impulse live: serving http://" << host << ":" << port << "/ (quit from the page, or Ctrl-C)" << std::endl;

    const auto t0 = std::chrono::steady_clock::now();
    auto last_sample = t0;
    std::int64_t done = 0;
    auto run_start = t0;
    while (!quit && !interrupt_signal()) {
        jobs.drain(running ? std::chrono::milliseconds(0) : std::chrono::milliseconds(50));
        if (!running || quit) {
            done = 0;
            run_start = std::chrono::steady_clock::now();
            continue;
        }
        try {
            session.step(1000);
        } catch (const std::exception& e) {
            failure = e.what();
            break;
        }
        done += 1000;
        const auto now = std::chrono::steady_clock::now();
        if (now - last_sample > std::chrono::milliseconds(500)) {
            flow_history.emplace_back(session.time(), session.flow_velocity());
            if (flow_history.size() > 600) flow_history.erase(flow_history.begin());
            last_sample = now;
        }
        if (rate_cap > 0) {  // hold back to the cap, a little at a time so jobs stay responsive
            const auto due = run_start + std::chrono::duration<double>(static_cast<double>(done) / rate_cap);
            while (std::chrono::steady_clock::now() < due && !quit && !interrupt_signal())
                jobs.drain(std::chrono::milliseconds(5));
        }
    }
    jobs.close();  // handlers still waiting get 503 at once; nothing queued runs any more
    svr.stop();
    server.join();
    if (!failure.empty()) {
        std::cerr << "impulse: " << failure << "\n";
        return 1;
    }
    if (!quiet) std::cout << "impulse live: stopped at event " << session.event() << std::endl;
    // Stopped by a signal: the shell's convention, as `run` does (130 for SIGINT, 143 for SIGTERM).
    return interrupt_signal() ? 128 + interrupt_signal() : 0;
}

}  // namespace impulse::cli
