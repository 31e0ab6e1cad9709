// Extended XYZ trajectory (OVITO and ASE read it): one frame per snapshot, written by its own
// thread from the snapshot queue, into trajectory.xyz.tmp, renamed to trajectory.xyz by finish().
// 2D positions and velocities get z = 0; per disk: species D, pos, velo, radius, class
// (0 rare, 1 frequent, 2 waiting for re-injection).
#pragma once
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "hopper.h"
#include "snapshot.h"
#include "snapshot_queue.h"

namespace impulse::cli {

class TrajectoryWriter {
public:
    TrajectoryWriter(std::filesystem::path file, const Geometry& geometry,
                     BoundedQueue<Snapshot>& queue);
    ~TrajectoryWriter();
    // Waits for the queue (closed by the caller) to drain, then renames into place. Returns an
    // error message, empty on success.
    std::string finish();
    std::int64_t frames() const { return frames_; }

private:
    void loop();
    std::filesystem::path file_, tmp_;
    Geometry geometry_;
    BoundedQueue<Snapshot>& queue_;
    std::ofstream out_;
    std::thread thread_;
    std::int64_t frames_ = 0;
    bool finished_ = false;
};

}  // namespace impulse::cli
