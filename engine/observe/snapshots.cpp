#include "observe/snapshots.h"

#include "engine.h"

namespace impulse {

void SnapshotObserver::on_window(const Window& w) {
    if (track_impulses_) {
        if (last_impulse_.empty()) last_impulse_.assign(w.engine.size(), 0.0f);
        for (const auto& r : w.records) {
            if (r.kind != CollisionKind::Disk) continue;
            last_impulse_[r.i] = last_impulse_[r.j] = static_cast<float>(r.impulse);
            impulse_sum_ += r.impulse;
            ++impulse_n_;
        }
    }
    const std::int64_t end = w.first_event + static_cast<std::int64_t>(w.records.size());
    if (next_ < 0) next_ = (w.first_event / every_ + 1) * every_;
    if (end < next_) return;
    while (next_ <= end) next_ += every_;
    Snapshot s = w.engine.snapshot(end);
    if (classes_) classes_->classify(s);
    if (flow_ && flow_->measured_time() > 0) s.flow_velocity = flow_->flow_velocity().value;
    if (track_impulses_) {
        const double mean = impulse_n_ > 0 ? impulse_sum_ / static_cast<double>(impulse_n_) : 1.0;
        s.last_impulse.resize(last_impulse_.size());
        for (std::size_t i = 0; i < last_impulse_.size(); ++i)
            s.last_impulse[i] = static_cast<float>(last_impulse_[i] / mean);
    }
    for (std::size_t q = 0; q + 1 < queues_.size(); ++q) queues_[q]->push(s);
    if (!queues_.empty()) queues_.back()->push(std::move(s));
    ++taken_;
}

}  // namespace impulse

namespace impulse {

void SnapshotObserver::save(CheckpointWriter& out) const {
    out.section("snapshots.v1");
    out.vec(last_impulse_);
    out.pod(impulse_sum_);
    out.pod(impulse_n_);
    out.pod(next_);
    out.pod(taken_);
}

void SnapshotObserver::load(CheckpointReader& in) {
    in.section("snapshots.v1");
    in.vec(last_impulse_);
    in.pod(impulse_sum_);
    in.pod(impulse_n_);
    in.pod(next_);
    in.pod(taken_);
}

}  // namespace impulse
