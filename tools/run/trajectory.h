// The trajectory writers: one frame per snapshot, each written by its own thread from its own
// bounded snapshot queue, so the event loop never waits on a file. Both write under a temporary
// name and move into place in finish(); a failed or abandoned writer removes what it wrote.
//
// trajectory.xyz: extended XYZ (ASE 3.22's ase.io.read, OVITO). 2D positions and velocities get
// z = 0. Per disk: species X (ASE's dummy atom, Z = 0: a disk is no element, and a real element's
// name would be a false claim), pos, velo (OVITO's name), momenta and masses (ASE derives its
// velocities from momenta / masses; a disk has mass 1, so momenta = velocities), radius, class
// (0 rare, 1 frequent, 2 waiting for re-injection) and last_impulse (the disk's latest disk-disk
// impulse over the running mean impulse). The comment line carries Lattice and pbc (T T F in the
// periodic box), Origin, Time (simulation time) and Event (collisions so far).
//
// trajectory.pvd + trajectory/frame_NNNNNN.vtp: a VTK XML PolyData series (ParaView, VTK's
// readers), one file per snapshot, ASCII data arrays; point data radius, class, velocity,
// last_impulse; each file's TimeValue field and the .pvd's timestep are the simulation time.
// Written into trajectory.tmp/ and trajectory.pvd.tmp, renamed into place by finish().
#pragma once
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "hopper.h"
#include "snapshot.h"
#include "snapshot_queue.h"

namespace impulse::cli {

// One extended-XYZ frame (the count line, the comment line, one line per disk).
std::string xyz_frame(const Snapshot& s, const Geometry& g);
// One VTK XML PolyData file for a snapshot.
std::string vtp_file(const Snapshot& s);
// The .pvd collection: one DataSet per (time, file) in the order given.
std::string pvd_file(const std::vector<std::pair<double, std::string>>& series);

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

// The .vtp series: `dir` (OUT/trajectory) holds the frames, `index` (OUT/trajectory.pvd) lists
// them with relative paths, so the folder can be moved as a whole.
class VtpSeriesWriter {
public:
    VtpSeriesWriter(std::filesystem::path dir, std::filesystem::path index, BoundedQueue<Snapshot>& queue);
    ~VtpSeriesWriter();
    // An error if the temporary folder could not be made (empty on success); checked by start.
    const std::string& open_error() const { return error_; }
    // As TrajectoryWriter::finish: drains, writes the index, moves both into place.
    std::string finish();
    std::int64_t frames() const { return static_cast<std::int64_t>(series_.size()); }

private:
    void loop();
    void discard();
    std::filesystem::path dir_, index_, tmp_dir_, tmp_index_;
    BoundedQueue<Snapshot>& queue_;
    std::vector<std::pair<double, std::string>> series_;
    std::string error_;  // the first failure; later frames are drained, not written
    std::thread thread_;
    bool finished_ = false;
};

}  // namespace impulse::cli
