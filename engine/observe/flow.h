// Flow velocity and discharge rate of a hopper.
// v_f is the time average of -<v_y> over the disks whose centres lie in a fixed horizontal band
// of the vertical section (analysis.flow_window_bottom..top above the funnel top): the state is
// sampled at the end of every window and weighted by the window's duration, so busy periods
// (many collisions per unit time) are not over-counted. The error is blocked over the windows,
// the block length chosen from the data (observe/blocking.h); the windows are kept as a
// DoublingSeries, so memory and checkpoints do not grow with the run. The discharge rate Q is disks
// leaving through the sieve per unit time.
#pragma once
#include <vector>

#include "observe/blocking.h"
#include "observe/observer.h"

namespace impulse {

class FlowObserver final : public Observer {
public:
    FlowObserver(double y_lo, double y_hi) : y_lo_(y_lo), y_hi_(y_hi) {}
    void on_window(const Window& w) override;
    void save(CheckpointWriter& out) const override;
    void load(CheckpointReader& in) override;

    BlockedEstimate flow_velocity() const { return series_.mean(); }
    // First against second half of the measured windows (the run's stationarity check).
    HalfComparison flow_velocity_halves() const;
    double discharge_rate() const { return time_ > 0 ? static_cast<double>(exits_) / time_ : 0; }
    double measured_time() const { return time_; }

private:
    double y_lo_, y_hi_;
    DoublingSeries series_;  // (dt v, dt) per window with disks in the band
    double time_ = 0;
    long long exits_ = 0;
};

}  // namespace impulse
