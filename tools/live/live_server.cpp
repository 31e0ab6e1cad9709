#include <arpa/inet.h>
#include <cerrno>
#include "live/live_server.h"

#include <httplib.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <iostream>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "live/live_page.h"

namespace impulse::cli {

std::vector<std::pair<std::string, JsonValue>> parse_flat_json(const std::string& body) {
    using nlohmann::json;
    std::set<std::string> seen;
    std::string twice;
    // The callback sees every key of the top-level object (depth 1) as it is read.
    const json::parser_callback_t on_key = [&](int depth, json::parse_event_t event, json& parsed) {
        if (event == json::parse_event_t::key && depth == 1 && parsed.is_string() &&
            !seen.insert(parsed.get<std::string>()).second && twice.empty())
            twice = parsed.get<std::string>();
        return true;
    };
    json doc;
    try {
        doc = json::parse(body, on_key);
    } catch (const json::exception& e) {
        std::string what = e.what();  // "[json.exception.parse_error.101] parse error at ..."
        if (const auto b = what.find("] "); what.rfind("[json.exception.", 0) == 0 && b != std::string::npos)
            what.erase(0, b + 2);
        throw std::runtime_error("malformed JSON: " + what);
    }
    if (!doc.is_object()) throw std::runtime_error("malformed JSON: expected an object");
    if (!twice.empty()) throw std::runtime_error("malformed JSON: the field '" + twice + "' is given twice");
    std::vector<std::pair<std::string, JsonValue>> out;
    for (const auto& [key, value] : doc.items()) {
        JsonValue v;
        if (value.is_string()) {
            v.text = value.get<std::string>();
        } else if (value.is_boolean()) {
            v.kind = JsonValue::Kind::Bool;
            v.number = value.get<bool>() ? 1 : 0;
        } else if (value.is_number()) {
            v.kind = JsonValue::Kind::Number;
            v.number = value.get<double>();
            v.text = value.dump();
            if (!std::isfinite(v.number)) throw std::runtime_error("malformed JSON: '" + key + "' is not a finite number");
        } else {
            throw std::runtime_error("malformed JSON: '" + key + "' must be a string, number or boolean");
        }
        out.emplace_back(key, std::move(v));
    }
    return out;
}

namespace {

struct HttpError : std::runtime_error {
    HttpError(int s, const std::string& m) : std::runtime_error(m), status(s) {}
    int status;
};

std::string json_reply(bool ok, const std::string& text) {
    return json_line({{"ok", ok}, {ok ? "message" : "error", text}});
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

// The HTTP threads run at a lower priority (nice 10) than the simulation: on a machine with
// few cores, clients that poll without pause would otherwise take the engine's core from it.
// Only ever lowered (allowed to anyone); where it fails, nothing changes.
void lower_priority() {
    const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
    if (::setpriority(PRIO_PROCESS, tid, 10) != 0) {}
}

// The connections: httplib hands every accepted connection to this queue. Up to `max` threads
// run them at once, started as they are needed (none waiting idle) and kept; beyond that,
// connections wait their turn. httplib's own pool is max(8, cores - 1) threads for ever, which a
// handful of idle sockets filled.
class ConnectionPool : public httplib::TaskQueue {
public:
    explicit ConnectionPool(std::size_t max) : max_(max) {}
    ~ConnectionPool() override { shutdown(); }
    void enqueue(std::function<void()> fn) override {
        std::lock_guard<std::mutex> lock(m_);
        jobs_.push_back(std::move(fn));
        if (jobs_.size() > waiting_ && threads_.size() < max_)
            threads_.emplace_back([this] { work(); });
        else
            cv_.notify_one();
    }
    // Runs what is queued, then joins every thread.
    void shutdown() override {
        std::vector<std::thread> all;
        {
            std::lock_guard<std::mutex> lock(m_);
            stop_ = true;
            all.swap(threads_);
        }
        cv_.notify_all();
        for (auto& t : all) t.join();
    }

private:
    void work() {
        lower_priority();
        std::unique_lock<std::mutex> lock(m_);
        while (true) {
            ++waiting_;
            cv_.wait(lock, [&] { return stop_ || !jobs_.empty(); });
            --waiting_;
            if (jobs_.empty()) return;  // stopping, nothing left
            auto fn = std::move(jobs_.front());
            jobs_.pop_front();
            lock.unlock();
            fn();
            lock.lock();
        }
    }
    const std::size_t max_;
    std::mutex m_;
    std::condition_variable cv_;
    std::deque<std::function<void()>> jobs_;
    std::vector<std::thread> threads_;
    std::size_t waiting_ = 0;
    bool stop_ = false;
};

// Slow clients: a connection that sends a byte just inside the 2 s read timeout never times out,
// and 128 of them would hold every connection thread for ever (httplib 0.11 has no deadline per
// request). So every connection is watched from accept to close: it is "busy" from the moment a
// request has been read until its answer is routed, and otherwise has kRequestDeadline to send a
// whole request (or to be closed by the keep-alive timeout). One that takes longer is shut down.
// A polling page sends a request well within that; a request cut into bytes cannot.
constexpr auto kRequestDeadline = std::chrono::seconds(10);

class ConnectionWatch {
public:
    using Clock = std::chrono::steady_clock;
    // From the routing hooks, which know the request's peer: busy from the request read to its
    // answer routed.
    void busy(const std::string& addr, int port, bool busy) {
        std::lock_guard<std::mutex> lock(m_);
        Entry& e = open_[addr + "|" + std::to_string(port)];
        e.busy = busy;
        e.since = Clock::now();
    }
    // httplib 0.11 hands out no accepted socket (the method that gets it is private), so the
    // connections are found the way the kernel lists them: every descriptor of this process that
    // is a connected socket (the listening one has no peer). Each is known by its peer from the
    // first scan that sees it; one idle in the middle of a request past the deadline is shut
    // down (its own thread then closes it). Returns how many were.
    int enforce(int listening) {
        const auto now = Clock::now();
        std::map<std::string, Entry> seen;
        int n = 0;
        std::error_code ec;
        std::lock_guard<std::mutex> lock(m_);
        for (const auto& d : std::filesystem::directory_iterator("/proc/self/fd", ec)) {
            const int fd = std::atoi(d.path().filename().c_str());
            if (fd == listening || std::filesystem::read_symlink(d.path(), ec).string().rfind("socket:", 0) != 0) continue;
            const std::string peer = peer_of(fd);
            if (peer.empty()) continue;
            auto it = open_.find(peer);
            Entry e = it != open_.end() ? it->second : Entry{now, false};
            if (!e.busy && now - e.since > kRequestDeadline) {
                ::shutdown(fd, SHUT_RDWR);
                e.since = now;  // once; its thread closes it
                ++n;
            }
            seen[peer] = e;
        }
        open_.swap(seen);  // peers gone are forgotten
        return n;
    }

private:
    struct Entry {
        Clock::time_point since;
        bool busy = false;
    };
    static std::string peer_of(int fd) {
        sockaddr_storage a{};
        socklen_t len = sizeof a;
        if (::getpeername(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) return "";
        char host[INET6_ADDRSTRLEN] = "";
        int port = 0;
        if (a.ss_family == AF_INET) {
            const auto* v4 = reinterpret_cast<const sockaddr_in*>(&a);
            ::inet_ntop(AF_INET, &v4->sin_addr, host, sizeof host);
            port = ntohs(v4->sin_port);
        } else if (a.ss_family == AF_INET6) {
            const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&a);
            ::inet_ntop(AF_INET6, &v6->sin6_addr, host, sizeof host);
            port = ntohs(v6->sin6_port);
        } else {
            return "";
        }
        return std::string(host) + "|" + std::to_string(port);
    }
    std::mutex m_;
    std::map<std::string, Entry> open_;  // by peer, "address|port" as httplib's Request has them
};

// What the simulation thread publishes for the handlers, which never touch the engine.
struct EngineState {
    std::atomic<std::uint64_t> commands{0};  // commands that changed something, run so far
    std::atomic<std::int64_t> event{0};      // collisions so far
    std::atomic<bool> running{true};
};

// One reply (the statistics, or the frame) made on the simulation thread and shared by every
// request. Requests are answered from the last one made, at once, as long as no command has
// run since; meanwhile a new one is made in the background when the engine has moved on and
// the last is at least 100 ms old and at least 9 times as old as it took the simulation thread
// to make (so making them never takes more than a tenth of that thread, whatever the number
// of viewers). After a command, requests wait for one made after it.
class SharedReply {
public:
    struct Made {
        std::string body;
        std::uint64_t commands = 0;
        std::int64_t event = 0;
        std::chrono::steady_clock::time_point at;
        std::chrono::steady_clock::duration cost{};
    };
    using Ptr = std::shared_ptr<const Made>;

    // `make` returns the body; it is run on the simulation thread (through `jobs`) and must
    // capture by value what it uses from the handler (a handler may have stopped waiting).
    template <class Make>
    Ptr get(JobQueue& jobs, const EngineState& state, const Make& make, std::chrono::seconds timeout) {
        const std::uint64_t need = state.commands.load();
        const auto deadline = std::chrono::steady_clock::now() + timeout;
        std::unique_lock<std::mutex> lock(m_);
        const std::uint64_t errors = errors_;
        while (true) {
            if (closed_) throw HttpError(503, "the simulation is stopping");
            if (errors_ != errors) throw HttpError(500, error_);
            if (latest_ && latest_->commands >= need) {
                if (!pending_ && due(state)) start(jobs, state, make);
                return latest_;
            }
            if (!pending_) start(jobs, state, make);
            if (cv_.wait_until(lock, deadline) == std::cv_status::timeout)
                throw HttpError(503, "the simulation did not answer in time");
        }
    }
    // Waiters get 503 at once, and nothing more is made.
    void close() {
        std::lock_guard<std::mutex> lock(m_);
        closed_ = true;
        cv_.notify_all();
    }

private:
    bool due(const EngineState& state) const {
        if (latest_->event == state.event.load()) return false;  // nothing new to show
        const auto age = std::chrono::steady_clock::now() - latest_->at;
        return age >= std::chrono::milliseconds(100) && age >= 9 * latest_->cost;
    }
    template <class Make>
    void start(JobQueue& jobs, const EngineState& state, const Make& make) {
        pending_ = true;
        jobs.submit([this, &state, make] {
            const auto t = std::chrono::steady_clock::now();
            auto m = std::make_shared<Made>();
            m->commands = state.commands.load();
            m->event = state.event.load();
            std::string error;
            try {
                m->body = make();
            } catch (const std::exception& e) {
                error = e.what();
            }
            m->at = std::chrono::steady_clock::now();
            m->cost = m->at - t;
            std::lock_guard<std::mutex> lock(m_);
            pending_ = false;
            if (error.empty()) {
                latest_ = std::move(m);
            } else {
                error_ = error;
                ++errors_;
            }
            cv_.notify_all();
        });
    }
    std::mutex m_;
    std::condition_variable cv_;
    Ptr latest_;
    bool pending_ = false, closed_ = false;
    std::uint64_t errors_ = 0;
    std::string error_;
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

namespace {

constexpr std::size_t kMaxBody = 4096;

// Waits for a job's answer: 503 when the simulation thread does not answer in 20 s, or has
// stopped taking jobs (the job was dropped unrun).
template <class Future>
auto await_job(Future fut) {
    if (fut.wait_for(std::chrono::seconds(20)) != std::future_status::ready)
        throw HttpError(503, "the simulation did not answer in time");
    try {
        return fut.get();
    } catch (const std::future_error&) {
        throw HttpError(503, "the simulation is stopping");
    }
}

void fail_reply(httplib::Response& res, int status, const std::string& what) {
    res.status = status;
    res.set_content(json_reply(false, what), "application/json");
}

// A command's body, read here a piece at a time so that the limit holds for a chunked body too
// (httplib checks only Content-Length, and would gather any chunked body whole).
std::string read_body(const httplib::ContentReader& read, httplib::Response& res) {
    std::string body;
    bool too_large = false;
    const bool whole = read([&](const char* data, std::size_t n) {
        if (body.size() + n > kMaxBody) {
            too_large = true;
            return false;
        }
        body.append(data, n);
        return true;
    });
    if (too_large || res.status == 413) {
        res.set_header("Connection", "close");
        throw HttpError(413, "request body too large (at most 4096 bytes)");
    }
    if (!whole) throw HttpError(400, "the request body could not be read");
    return body;
}

// The fields of a command, checked: only known names, "command" a string.
class CommandFields {
public:
    explicit CommandFields(const std::string& body) {
        try {
            fields_ = parse_flat_json(body);
        } catch (const std::exception& e) {
            throw HttpError(400, e.what());
        }
        for (const auto& [k, v] : fields_)
            if (k != "command" && k != "key" && k != "value" && k != "file")
                throw HttpError(400, "unknown field '" + k + "' (command, key, value, file)");
        const JsonValue* c = get("command");
        if (!c || c->kind != JsonValue::Kind::String) throw HttpError(400, "missing \"command\" (a string)");
        command = c->text;
    }
    const JsonValue* get(const char* name) const {
        for (const auto& [k, v] : fields_)
            if (k == name) return &v;
        return nullptr;
    }
    double number(const char* name) const {
        const JsonValue* v = get(name);
        if (!v || v->kind != JsonValue::Kind::Number) throw HttpError(400, command + ": \"" + name + "\" must be a number");
        return v->number;
    }
    std::string command;

private:
    std::vector<std::pair<std::string, JsonValue>> fields_;
};

// One `impulse live --serve`: the HTTP server, its handlers, and the simulation loop that owns
// the session. The members marked "simulation thread only" are touched by jobs and the loop,
// never by a handler directly.
class LiveServer {
public:
    LiveServer(LiveSession& session, fs::path out) : session_(session), out_(std::move(out)) {}
    int serve(const std::string& host, int port, bool quiet);

private:
    void configure();
    void add_routes();
    template <class Make>
    void shared_answer(SharedReply& reply, const Make& make, const char* type, httplib::Response& res);
    void get_frame(httplib::Response& res);
    void get_stats(httplib::Response& res);
    void post_command(const httplib::ContentReader& read, httplib::Response& res);
    std::string command(const CommandFields& f);
    template <class MakeLine>
    std::string session_command(const MakeLine& make_line, bool clears_history);
    std::string file_command(const CommandFields& f);
    void simulate();

    LiveSession& session_;
    const fs::path out_;
    JobQueue jobs_;
    bool running_ = true, quit_ = false;  // simulation thread only
    double rate_cap_ = 0;                 // collisions per second, 0: as fast as it goes
    std::vector<std::pair<double, double>> flow_history_;  // simulation thread only
    std::string failure_;
    EngineState state_;  // published by the simulation thread
    SharedReply frame_reply_, stats_reply_;
    ConnectionWatch watch_;
    httplib::Server svr_;
    int listen_socket_ = -1;
};

// Timeouts, limits, the connection pool and the watch's hooks.
void LiveServer::configure() {
    svr_.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response&) {
        watch_.busy(req.remote_addr, req.remote_port, true);
        return httplib::Server::HandlerResponse::Unhandled;
    });
    svr_.set_post_routing_handler([this](const httplib::Request& req, httplib::Response&) {
        watch_.busy(req.remote_addr, req.remote_port, false);
    });
    svr_.set_payload_max_length(kMaxBody);  // a larger Content-Length gets 413 unread
    // Idle and slow connections: 2 s without a byte (a half-open request, or keep-alive with no
    // next request) and the connection is closed; a reader that takes no bytes for 5 s too.
    svr_.set_read_timeout(2, 0);
    svr_.set_keep_alive_timeout(2);
    svr_.set_keep_alive_max_count(100);
    svr_.set_write_timeout(5, 0);
    svr_.new_task_queue = [] { return new ConnectionPool(128); };
    svr_.set_tcp_nodelay(true);  // small answers go out at once, not after a delayed ACK
    // httplib listens with a backlog of 5: many viewers connecting at once would have their
    // connections dropped and retried a second later. Listening again on the same socket only
    // raises the backlog (Linux).
    svr_.set_socket_options([this](socket_t sock) {
        httplib::default_socket_options(sock);
        listen_socket_ = sock;
    });
    svr_.set_error_handler([](const httplib::Request&, httplib::Response& res) {
        if (res.body.empty() || res.status == 413) {  // 413: also when httplib stopped a chunked body first
            const std::string what = res.status == 404   ? "no such page (/, /frame.png, /api/stats, /api/progress, /api/command)"
                                     : res.status == 413 ? "request body too large (at most 4096 bytes)"
                                                         : "bad request";
            res.set_content(json_reply(false, what), "application/json");
        }
    });
}

void LiveServer::add_routes() {
    svr_.Get("/", [](const httplib::Request&, httplib::Response& res) { res.set_content(kLivePage, "text/html; charset=utf-8"); });
    svr_.Get("/frame.png", [this](const httplib::Request&, httplib::Response& res) { get_frame(res); });
    // The engine's progress, from what the simulation thread publishes: never waits for it.
    svr_.Get("/api/progress", [this](const httplib::Request&, httplib::Response& res) {
        res.set_header("Cache-Control", "no-store");
        res.set_content(json_line({{"event", state_.event.load()}, {"running", state_.running.load()}}),
                        "application/json");
    });
    svr_.Get("/api/stats", [this](const httplib::Request&, httplib::Response& res) { get_stats(res); });
    svr_.Post("/api/command", [this](const httplib::Request&, httplib::Response& res, const httplib::ContentReader& read) {
        post_command(read, res);
    });
}

// Answers from a shared reply (the frame or the statistics), made by `make` on the simulation
// thread when a new one is due.
template <class Make>
void LiveServer::shared_answer(SharedReply& reply, const Make& make, const char* type, httplib::Response& res) {
    try {
        const SharedReply::Ptr made = reply.get(jobs_, state_, make, std::chrono::seconds(20));
        res.set_header("Cache-Control", "no-store");
        res.set_content(made->body, type);
    } catch (const HttpError& e) {
        fail_reply(res, e.status, e.what());
    } catch (const std::exception& e) {
        fail_reply(res, 500, e.what());
    }
}

void LiveServer::get_frame(httplib::Response& res) {
    shared_answer(frame_reply_, [this] { return render::encode_png(session_.frame_image()); }, "image/png", res);
}

void LiveServer::get_stats(httplib::Response& res) {
    shared_answer(stats_reply_, [this] {
        Json s = session_.stats_json();  // then the server's own fields
        nlohmann::ordered_json history = nlohmann::ordered_json::array();
        for (const auto& [t, v] : flow_history_)
            history.push_back({t, std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr)});
        s.add("running", running_).add("rate_cap", rate_cap_).add("flow_history", history);
        return json_line(s.value());
    }, "application/json", res);
}

void LiveServer::post_command(const httplib::ContentReader& read, httplib::Response& res) {
    try {
        const CommandFields fields(read_body(read, res));
        std::string message = command(fields);
        while (!message.empty() && message.back() == '\n') message.pop_back();
        res.set_content(json_reply(true, message), "application/json");
    } catch (const HttpError& e) {
        fail_reply(res, e.status, e.what());
    }
}

// Runs one command (on the simulation thread, through a job) and returns its message.
std::string LiveServer::command(const CommandFields& f) {
    const std::string& cmd = f.command;
    if (cmd == "set") {
        const JsonValue* k = f.get("key");
        if (!k || k->kind != JsonValue::Kind::String) throw HttpError(400, "set: \"key\" must be a string");
        const std::string line = "set " + k->text + " " + format_double(f.number("value"));
        return session_command([line] { return line; }, true);
    }
    if (cmd == "rate") {
        const double v = f.number("value");
        if (!(v >= 0 && v <= 1e9)) throw HttpError(400, "rate: collisions per second in [0, 1e9] (0: no cap)");
        await_job(jobs_.submit([this, v] {
            rate_cap_ = v;
            ++state_.commands;
        }));
        return "rate cap " + format_double(v) + " collisions/s";
    }
    if (cmd == "run" || cmd == "pause") {
        const bool r = cmd == "run";
        await_job(jobs_.submit([this, r] {
            running_ = r;
            state_.running = r;
            ++state_.commands;
        }));
        return r ? "running" : "paused";
    }
    if (cmd == "reset" || cmd == "save" || cmd == "frame") return file_command(f);
    if (cmd == "quit") {
        await_job(jobs_.submit([this] { quit_ = true; }));
        return "stopping";
    }
    throw HttpError(400, "unknown command '" + cmd + "' (run, pause, set, rate, reset, save, frame, quit)");
}

// A line for the session's own command reader, made (by `make_line`, which captures by value)
// and run on the simulation thread; what it refuses is a 400 with its message. A change of
// parameter starts the flow history afresh.
template <class MakeLine>
std::string LiveServer::session_command(const MakeLine& make_line, bool clears_history) {
    const std::string message = await_job(jobs_.submit([this, make_line, clears_history]() -> std::string {
        std::string reply;
        try {
            session_.execute(make_line(), reply);
            if (clears_history) flow_history_.clear();
            ++state_.commands;
        } catch (const std::exception& e) {
            return std::string("!") + e.what();
        }
        return reply;
    }));
    if (!message.empty() && message[0] == '!') throw HttpError(400, message.substr(1));
    return message;
}

// reset, save and frame; the last two write in the live folder, under the name given (a plain
// file name) or one stamped with the event.
std::string LiveServer::file_command(const CommandFields& f) {
    const std::string& cmd = f.command;
    std::string file;
    if (const JsonValue* v = f.get("file")) {
        if (v->kind != JsonValue::Kind::String || v->text.empty() || v->text.find_first_of("/\\") != std::string::npos ||
            v->text[0] == '.')
            throw HttpError(400, cmd + ": \"file\" must be a plain file name (it is written in the live folder)");
        file = v->text;
    }
    // The name is made on the simulation thread, in the job that writes: the event it is stamped
    // with is the one written.
    return session_command([this, cmd, file] {
        if (cmd == "reset") return cmd;
        const std::string stamp = std::to_string(session_.event());
        const std::string name = !file.empty() ? file : cmd == "save" ? "checkpoint-" + stamp + ".live" : "frame-" + stamp + ".png";
        return cmd + " " + (out_ / name).string();
    }, false);
}

// The simulation loop: jobs between chunks of 1000 collisions, the flow velocity sampled every
// half second, and the rate cap held. Ends on quit, a signal, or an engine error (failure_).
void LiveServer::simulate() {
    const auto t0 = std::chrono::steady_clock::now();
    auto last_sample = t0;
    std::int64_t done = 0;
    auto run_start = t0;
    while (!quit_ && !interrupt_signal()) {
        jobs_.drain(running_ ? std::chrono::milliseconds(0) : std::chrono::milliseconds(50));
        if (!running_ || quit_) {
            done = 0;
            run_start = std::chrono::steady_clock::now();
            continue;
        }
        try {
            session_.step(1000);
        } catch (const std::exception& e) {
            failure_ = e.what();
            break;
        }
        done += 1000;
        state_.event = session_.event();
        const auto now = std::chrono::steady_clock::now();
        if (now - last_sample > std::chrono::milliseconds(500)) {
            flow_history_.emplace_back(session_.time(), session_.flow_velocity());
            if (flow_history_.size() > 600) flow_history_.erase(flow_history_.begin());
            last_sample = now;
        }
        if (rate_cap_ > 0) {  // hold back to the cap, a little at a time so jobs stay responsive
            const auto due = run_start + std::chrono::duration<double>(static_cast<double>(done) / rate_cap_);
            while (std::chrono::steady_clock::now() < due && !quit_ && !interrupt_signal())
                jobs_.drain(std::chrono::milliseconds(5));
        }
    }
}

int LiveServer::serve(const std::string& host, int port, bool quiet) {
    configure();
    add_routes();
    if (!svr_.bind_to_port(host.c_str(), port)) {
        std::cerr << "impulse: cannot listen on " << host << ":" << port << " (in use, or not an address of this machine)\n";
        return 1;
    }
    if (listen_socket_ >= 0) ::listen(listen_socket_, 128);
    state_.event = session_.event();
    std::thread server([this] {
        lower_priority();
        svr_.listen_after_bind();
    });
    std::atomic<bool> watching{true};
    std::thread watchdog([this, &watching] {
        while (watching) {
            watch_.enforce(listen_socket_);
            std::this_thread::sleep_for(std::chrono::milliseconds(500));
        }
    });
    // stop() does nothing until the server has started listening: wait for that first, so an
    // early quit or signal cannot leave join() waiting for ever.
    for (int k = 0; k < 5000 && !svr_.is_running(); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    if (!quiet) std::cout << "impulse live: serving http://" << host << ":" << port << "/ (quit from the page, or Ctrl-C)" << std::endl;
    simulate();
    jobs_.close();  // handlers still waiting get 503 at once; nothing queued runs any more
    frame_reply_.close();
    stats_reply_.close();
    svr_.stop();
    server.join();
    watching = false;
    watchdog.join();
    if (!failure_.empty()) {
        std::cerr << "impulse: " << failure_ << "\n";
        return 1;
    }
    if (!quiet) std::cout << "impulse live: stopped at event " << session_.event() << std::endl;
    // Stopped by a signal: the shell's convention, as `run` does (130 for SIGINT, 143 for SIGTERM).
    return interrupt_signal() ? 128 + interrupt_signal() : 0;
}

}  // namespace

int serve_live(LiveSession& session, const std::string& address, const fs::path& out, bool quiet) {
    std::string host;
    int port = 0;
    if (auto err = parse_serve_address(address, host, port); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    LiveServer server(session, out);
    return server.serve(host, port, quiet);
}

}  // namespace impulse::cli
