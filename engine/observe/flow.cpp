#include "observe/flow.h"

#include <cmath>

#include "engine.h"

namespace impulse {

BatchMean batch_mean(const std::vector<double>& x, const std::vector<double>& w, int batches) {
    BatchMean r;
    double sw = 0, swx = 0;
    for (std::size_t k = 0; k < x.size(); ++k) {
        sw += w[k];
        swx += w[k] * x[k];
    }
    if (sw <= 0) return r;
    r.mean = swx / sw;
    const std::size_t n = x.size();
    if (n < static_cast<std::size_t>(2 * batches)) return r;  // too few samples for an error
    std::vector<double> means;
    for (int b = 0; b < batches; ++b) {
        const std::size_t lo = n * b / batches, hi = n * (b + 1) / batches;
        double bw = 0, bwx = 0;
        for (std::size_t k = lo; k < hi; ++k) {
            bw += w[k];
            bwx += w[k] * x[k];
        }
        if (bw > 0) means.push_back(bwx / bw);
    }
    if (means.size() < 2) return r;
    double m = 0;
    for (double v : means) m += v;
    m /= static_cast<double>(means.size());
    double var = 0;
    for (double v : means) var += (v - m) * (v - m);
    var /= static_cast<double>(means.size() - 1);
    r.error = std::sqrt(var / static_cast<double>(means.size()));
    return r;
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
