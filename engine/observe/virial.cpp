#include "observe/virial.h"

#include "engine.h"

namespace impulse {

void VirialObserver::on_window(const Window& w) {
    const Engine& e = w.engine;
    sigma_ = e.params().sigma;
    n_disks_ = static_cast<double>(e.size());
    double si = 0;
    long long n = 0;
    for (const auto& rec : w.records)
        if (rec.kind == CollisionKind::Disk) {
            si += rec.impulse;
            ++n;
        }
    sum_i_ += si;
    n_ += n;
    const double dt = w.t_end - w.t_begin;
    if (!(dt > 0)) return;
    const double T = e.temperature();
    time_ += dt;
    sum_tdt_ += T * dt;
    // Per-window estimate of Z - 1, weighted by the window's duration.
    z_.add(dt * (sigma_ * si / (2.0 * n_disks_ * T * dt)), dt);
}

BlockedEstimate VirialObserver::compressibility() const {
    BlockedEstimate b = z_.mean();
    b.value = time_ > 0 ? 1.0 + sigma_ * sum_i_ / (2.0 * n_disks_ * temperature() * time_) : 0;
    return b;
}

double VirialObserver::collision_rate() const {
    return time_ > 0 ? 2.0 * static_cast<double>(n_) / (n_disks_ * time_) : 0;
}

}  // namespace impulse

namespace impulse {

void VirialObserver::save(CheckpointWriter& out) const {
    out.section("virial.v2");
    out.pod(sigma_);
    out.pod(n_disks_);
    out.pod(sum_i_);
    out.pod(time_);
    out.pod(sum_tdt_);
    out.pod(n_);
    z_.save(out);
}

void VirialObserver::load(CheckpointReader& in) {
    in.section("virial.v2");
    in.pod(sigma_);
    in.pod(n_disks_);
    in.pod(sum_i_);
    in.pod(time_);
    in.pod(sum_tdt_);
    in.pod(n_);
    z_.load(in);
}

}  // namespace impulse
