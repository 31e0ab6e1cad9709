// Impulse and speed distributions as densities, with batch-means error bars (PHYSICS.md §5).
// Pure functions of recorded samples: testable alone, and the run's CSV files are written from
// their results by the CLI.
#pragma once
#include <cstdint>
#include <vector>

namespace impulse {

struct Bins {
    bool log = false;      // logarithmic bins (else linear)
    double lo = 0, hi = 8; // range (log: lo > 0)
    int count = 400;
    double edge(int k) const;  // k = 0..count
};

struct Histogram {
    Bins bins;
    std::vector<double> centre, count, density, error;  // density integrates to 1 over the range
    std::int64_t samples = 0;                           // all samples, in range or not
};

// Density of `x` (already scaled, e.g. i = I/<I>) normalised by `norm` samples (the total that
// the distribution is a fraction of: pass x.size() for a normalised P, or the total of a larger
// set for a split such as frequent/rare, so the parts add up to the whole). Errors from
// `batches` contiguous batch means of the density (samples in recorded order).
Histogram histogram(const std::vector<double>& x, const Bins& bins, double norm, int batches = 20);

struct Ratio {
    double value = 0, error = 0;
    double i_peak = 0, p_peak = 0, p_min = 0;
};

// P(I_peak) / P(I_min) for samples in units of <I> (PHYSICS.md §5): P(I_min) from the fraction
// of samples in [i_min * 2/3, i_min * 4/3] (the bin [0.005, 0.01] for i_min = 0.0075) over its
// width; P(I_peak) the largest density of linear bins of width 0.02 above i_min. Error from 20
// batch means. value = 0 when P(I_min) is 0.
Ratio ratio_peak_min(const std::vector<double>& i, double i_min);

}  // namespace impulse
