#include "observe/flow.h"

#include <cmath>

#include "engine.h"

namespace impulse {

HalfComparison FlowObserver::flow_velocity_halves() const { return series_.halves(); }

void FlowObserver::on_window(const Window& w) {
    for (const auto& rec : w.records)
        if (rec.kind == CollisionKind::SieveExit) ++exits_;
    const double dt = w.t_end - w.t_begin;
    if (!(dt > 0)) return;
    time_ += dt;
    double sum = 0;
    int n = 0;
    const Engine& e = w.engine;
    for (std::size_t i = 0; i < e.size(); ++i) {
        if (e.parked(i)) continue;
        const double y = e.position(i).y();
        if (y >= y_lo_ && y < y_hi_) {
            sum -= e.velocity(i).y();
            ++n;
        }
    }
    if (n == 0) return;  // band empty in this window: no sample (the band is set inside the pile)
    series_.add(dt * (sum / n), dt);
}

}  // namespace impulse

namespace impulse {

void FlowObserver::save(CheckpointWriter& out) const {
    out.section("flow.v2");
    series_.save(out);
    out.pod(time_);
    out.pod(exits_);
}

void FlowObserver::load(CheckpointReader& in) {
    in.section("flow.v2");
    series_.load(in);
    in.pod(time_);
    in.pod(exits_);
}

}  // namespace impulse
