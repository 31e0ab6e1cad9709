#include "observe/flow.h"

#include <cmath>

#include "engine.h"

namespace impulse {

HalfComparison FlowObserver::flow_velocity_halves() const {
    std::vector<double> sums;
    sums.reserve(2 * v_.size());
    for (std::size_t k = 0; k < v_.size(); ++k) {
        sums.push_back(dt_[k] * v_[k]);
        sums.push_back(dt_[k]);
    }
    return compare_halves(sums, 2, [](std::span<const double> s) { return s[1] > 0 ? s[0] / s[1] : std::nan(""); });
}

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
    v_.push_back(sum / n);
    dt_.push_back(dt);
}

}  // namespace impulse

namespace impulse {

void FlowObserver::save(CheckpointWriter& out) const {
    out.section("flow.v1");
    out.vec(v_);
    out.vec(dt_);
    out.pod(time_);
    out.pod(exits_);
}

void FlowObserver::load(CheckpointReader& in) {
    in.section("flow.v1");
    in.vec(v_);
    in.vec(dt_);
    in.pod(time_);
    in.pod(exits_);
}

}  // namespace impulse
