// Post-processing of a run's results that the engine does not do itself: the model's P(v) fitted
// to the approach speeds the engine histogrammed. Called wherever results are finished (the run
// pipeline, the benches), before they are written or timed.
#pragma once
#include "observe/measurements.h"

namespace impulse::analysis {

// Fills m.fit_v0, fit_s and fit_v_star with the maximum-likelihood Gaussian core + exponential
// tail (fit_speed_distribution, analysis/model.h) of the histogram m.fit_on_rare_on_frequent
// names: speed_rare_on_frequent, or speed_all. Leaves them at 0 when that histogram was never
// made (no disk-disk collisions measured, or impulses not measured).
void fit_speed_model(MeasureResults& m);

}  // namespace impulse::analysis
