// Takes a Snapshot every `every` collisions (at the first window end at or after each multiple,
// so exactly there when `every` is a multiple of analysis.window) and hands a copy to each
// consumer's bounded queue (renderer, trajectory writer). Disk classes come from the
// frequent-collider measurement when there is one. Each disk's last impulse (in units of the
// running mean impulse) is tracked only when asked for, for impulse colouring.
#pragma once
#include <vector>

#include "observe/flow.h"
#include "observe/measurements.h"
#include "observe/observer.h"
#include "snapshot.h"
#include "snapshot_queue.h"

namespace impulse {

class SnapshotObserver final : public Observer {
public:
    SnapshotObserver(std::int64_t every, std::vector<BoundedQueue<Snapshot>*> queues,
                     const Measurements* classes = nullptr, bool last_impulses = false)
        : every_(every), queues_(std::move(queues)), classes_(classes), track_impulses_(last_impulses) {}
    void on_window(const Window& w) override;
    void save(CheckpointWriter& out) const override;
    void load(CheckpointReader& in) override;
    std::int64_t taken() const { return taken_; }
    void show_flow(const FlowObserver* flow) { flow_ = flow; }  // v_f measured so far into each snapshot

private:
    std::int64_t every_;
    std::vector<BoundedQueue<Snapshot>*> queues_;
    const Measurements* classes_;
    const FlowObserver* flow_ = nullptr;
    bool track_impulses_;
    std::vector<float> last_impulse_;
    double impulse_sum_ = 0;
    std::int64_t impulse_n_ = 0;
    std::int64_t next_ = -1;
    std::int64_t taken_ = 0;
};

}  // namespace impulse
