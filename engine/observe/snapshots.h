// Takes a Snapshot every `every` collisions (at the first window end at or after each multiple,
// so exactly there when `every` is a multiple of analysis.window) and hands it to a bounded queue.
// Disk classes come from the frequent-collider measurement when there is one.
#pragma once
#include "observe/measurements.h"
#include "observe/observer.h"
#include "snapshot.h"
#include "snapshot_queue.h"

namespace impulse {

class SnapshotObserver final : public Observer {
public:
    SnapshotObserver(std::int64_t every, BoundedQueue<Snapshot>& queue,
                     const Measurements* classes = nullptr)
        : every_(every), queue_(queue), classes_(classes) {}
    void on_window(const Window& w) override;
    std::int64_t taken() const { return taken_; }

private:
    std::int64_t every_;
    BoundedQueue<Snapshot>& queue_;
    const Measurements* classes_;
    std::int64_t next_ = -1;
    std::int64_t taken_ = 0;
};

}  // namespace impulse
