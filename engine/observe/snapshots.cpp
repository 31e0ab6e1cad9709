#include "observe/snapshots.h"

#include "engine.h"

namespace impulse {

void SnapshotObserver::on_window(const Window& w) {
    const std::int64_t end = w.first_event + static_cast<std::int64_t>(w.records.size());
    if (next_ < 0) next_ = (w.first_event / every_ + 1) * every_;
    if (end < next_) return;
    while (next_ <= end) next_ += every_;
    Snapshot s = w.engine.snapshot(end);
    if (classes_) classes_->classify(s);
    queue_.push(std::move(s));
    ++taken_;
}

}  // namespace impulse
