// Pressure from the collision virial and the collision rate, for elastic validation boxes
// (docs/physics.md §4a, §4b). With T = KE/(N-1) and zero total momentum,
//   Z = PA/(NkT) = 1 + sigma * sum(I) / (2 N T t),
// summed over disk-disk collisions in the measured time t. The collision rate is per disk per
// unit time, 2 n_coll / (N t). T is the time average over windows (constant when elastic).
#pragma once
#include <vector>

#include "observe/flow.h"
#include "observe/observer.h"

namespace impulse {

class VirialObserver final : public Observer {
public:
    void on_window(const Window& w) override;
    void save(CheckpointWriter& out) const override;
    void load(CheckpointReader& in) override;

    BlockedEstimate compressibility() const;
    double collision_rate() const;
    double mean_impulse() const { return n_ > 0 ? sum_i_ / static_cast<double>(n_) : 0; }
    double temperature() const { return time_ > 0 ? sum_tdt_ / time_ : 0; }
    long long collisions() const { return n_; }

private:
    double sigma_ = 1;
    double n_disks_ = 0;
    double sum_i_ = 0, time_ = 0, sum_tdt_ = 0;
    long long n_ = 0;
    DoublingSeries z_;  // (dt (Z - 1), dt) per window, for blocked errors
};

}  // namespace impulse
