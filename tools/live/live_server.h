// The browser view of `impulse live --serve`: an HTTP server (Debian's cpp-httplib) on loopback
// by default, serving one self-contained page (no external scripts or fonts), the live frame as
// PNG, the statistics, and a small JSON API the page uses and scripts can use too:
//
//   GET  /                 the page
//   GET  /frame.png        the current state, drawn when asked (no viewer: no rendering)
//   GET  /api/stats        {"running", "rate_cap", "event", "time", parameters, flow_velocity,
//                           mean_impulse, ratio_peak_min, s_max, frequent_fraction, "p_i": [...],
//                           "steerable": [{"key", "value", "unit", "help"}, ...] (the page's
//                           controls), "flow_history": [[time, v_f], ...]}
//   POST /api/command      {"command": "run" | "pause" | "set" | "rate" | "reset" | "save" |
//                           "frame" | "quit", "key": ..., "value": ..., "file": ...}
//                          -> {"ok": true, "message": ...}, or 4xx {"ok": false, "error": ...}
//
// The simulation runs on its own thread and owns the engine and the GL context; HTTP handlers
// hand it jobs and wait for the answer. Frames and statistics are made there at most once per
// state of the engine (and, while it runs, at most every 100 ms and at most a tenth of that
// thread's time) and shared by every request that asks meanwhile: any number of viewers cost the
// engine what one does. Connections are served by a pool that grows to 128 threads; a connection
// that sends nothing for 2 s (half-open, or an idle keep-alive) is closed, so idle sockets cannot
// hold the handlers.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "live/live_session.h"

namespace impulse::cli {

// Serves until a quit command, SIGINT or SIGTERM. `address` is "HOST:PORT" (HOST defaults to
// 127.0.0.1, PORT to 8765). Returns the exit code (1 when the address cannot be bound).
int serve_live(LiveSession& session, const std::string& address, const fs::path& out, bool quiet);

// Checks `address` ("HOST:PORT", "[IPv6]:PORT", "HOST" or ":PORT") and splits it; returns a
// one-line error (empty when it is good). cmd_live checks it before the output folder exists.
std::string parse_serve_address(const std::string& address, std::string& host, int& port);

// Parses a flat JSON object of strings, numbers and booleans (what the API accepts) with
// nlohmann-json: strict RFC 8259 (no hex or other non-JSON numbers, every escape checked, backslash-u
// escapes and surrogate pairs decoded, UTF-8 validated), and a key given twice is refused.
// Throws std::runtime_error with a one-line reason for anything else.
struct JsonValue {
    enum class Kind { String, Number, Bool } kind = Kind::String;
    std::string text;
    double number = 0;
};
std::vector<std::pair<std::string, JsonValue>> parse_flat_json(const std::string& body);

}  // namespace impulse::cli
