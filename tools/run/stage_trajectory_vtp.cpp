// The .vtp trajectory series (output.trajectory = "vtp"): a writer thread on its own bounded
// snapshot queue. Resumable like trajectory.xyz: at a checkpoint the writer drains its queue and
// the section lists the frames written; a resumed run removes any later ones and goes on.
#include "run/stages.h"

#include "check.h"

namespace impulse::cli {

std::string VtpStage::start(const RunContext& ctx) {
    writer_ = std::make_unique<VtpSeriesWriter>(ctx.out / "trajectory", ctx.out / "trajectory.pvd", queue_,
                                                ctx.progress.resumed ? &section_ : nullptr);
    return writer_->open_error();
}

void VtpStage::before_checkpoint(const RunContext&) {
    if (auto err = writer_->pause(); !err.empty()) throw InvariantError(err);
    section_.frames = writer_->written();
    waits_ += queue_.waits();
}

void VtpStage::after_checkpoint(const RunContext&) { writer_->carry_on(); }

void VtpStage::finish(const RunContext&, RunEnd& end, Json& s) {
    const std::int64_t waits = waits_ + queue_.waits();
    if (auto err = writer_->finish(); !err.empty()) end.fail(err);
    section_.frames = writer_->written();  // the final state's: the whole series
    s.add("trajectory_waits", waits).add("trajectory", "trajectory.pvd");
}

}  // namespace impulse::cli
