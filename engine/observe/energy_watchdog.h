// The energy invariant, checked between chunks of a run: where nothing is re-injected, the total
// energy (kinetic + potential) may only fall in a dissipative scene and must stay put in an
// elastic one. The tolerance leaves room for roundoff and the 1e-15 d wall projections:
// 1e-9 of (|E| + KE + N m g d). A violation throws InvariantError saying what, how much and when.
#pragma once
#include <cmath>
#include <sstream>

#include "check.h"

namespace impulse {

class EnergyWatchdog {
public:
    // `scale`: N m g d, the size of the potential-energy term.
    EnergyWatchdog(double initial, bool dissipative, double scale)
        : energy_(initial), lossy_(dissipative), scale_(scale) {}

    void check(double total, double kinetic, double time, std::int64_t event) {
        const double tol = 1e-9 * (std::fabs(energy_) + kinetic + scale_);
        if (total > energy_ + tol || (!lossy_ && total < energy_ - tol)) {
            std::ostringstream os;
            os.precision(12);
            os << "energy " << (total > energy_ ? "grew" : "fell") << " from " << energy_ << " to " << total
               << " by t = " << time << " (event " << event << ")"
               << (lossy_ ? " in a dissipative scene" : " in an elastic scene");
            throw InvariantError(os.str());
        }
        if (lossy_) energy_ = total;
    }
    double energy() const { return energy_; }
    void set_energy(double e) { energy_ = e; }  // resumed from a checkpoint

private:
    double energy_;
    bool lossy_;
    double scale_;
};

}  // namespace impulse
