// The .vtp trajectory series (output.trajectory = "vtp"): a writer thread on its own bounded
// snapshot queue. Not resumable, like trajectory.xyz: TrajectoryStage::refuse already refuses
// any trajectory with checkpoints.
#include "run/stages.h"

namespace impulse::cli {

std::string VtpStage::start(const RunContext& ctx) {
    writer_ = std::make_unique<VtpSeriesWriter>(ctx.out / "trajectory", ctx.out / "trajectory.pvd", queue_);
    return writer_->open_error();
}

void VtpStage::finish(const RunContext&, RunEnd& end, Json& s) {
    if (auto err = writer_->finish(); !err.empty()) end.fail(err);
    s.add("trajectory_waits", queue_.waits()).add("trajectory", "trajectory.pvd");
}

}  // namespace impulse::cli
