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
#include "run/run_state.h"
#include "snapshot.h"
#include "snapshot_queue.h"

namespace impulse::cli {

// One extended-XYZ frame (the count line, the comment line, one line per disk).
std::string xyz_frame(const Snapshot& s, const Geometry& g);
// One VTK XML PolyData file for a snapshot.
std::string vtp_file(const Snapshot& s);
// The .pvd collection: one DataSet per (time, file) in the order given.
std::string pvd_file(const std::vector<std::pair<double, std::string>>& series);

// Both writers stop for a checkpoint (pause: the queue drained, every frame so far on disk) and
// carry on after it, and a resumed run's writer takes up the files a checkpoint describes.
class TrajectoryWriter {
public:
    // `resume`: where a resumed run's checkpoint left the file (it is cut back to that and
    // appended to); null: a new file.
    TrajectoryWriter(std::filesystem::path file, const Geometry& geometry, BoundedQueue<Snapshot>& queue,
                     const XyzCheckpoint* resume = nullptr);
    ~TrajectoryWriter();
    // An error if the file could not be opened or taken up (empty on success); checked by start.
    const std::string& open_error() const { return error_; }
    // Closes the queue, waits until it is drained and flushes: an error, empty on success.
    std::string pause();
    // Reopens the queue and the writer thread after pause().
    void carry_on();
    // Waits for the queue (closed by the caller) to drain, then renames into place. Returns an
    // error message, empty on success.
    std::string finish();
    std::int64_t frames() const { return frames_; }
    PartDigest written() const { return written_; }

private:
    void loop();
    std::filesystem::path file_, tmp_;
    Geometry geometry_;
    BoundedQueue<Snapshot>& queue_;
    std::ofstream out_;
    std::thread thread_;
    std::int64_t frames_ = 0;
    PartDigest written_{0, kDigestStart};  // what the file holds, in size and digest
    std::string error_;
    bool resumed_;
    bool finished_ = false;
};

// The .vtp series: `dir` (OUT/trajectory) holds the frames, `index` (OUT/trajectory.pvd) lists
// them with relative paths, so the folder can be moved as a whole.
class VtpSeriesWriter {
public:
    // `resume`: the frames a resumed run's checkpoint lists (later ones are removed); null: new.
    VtpSeriesWriter(std::filesystem::path dir, std::filesystem::path index, BoundedQueue<Snapshot>& queue,
                    const VtpCheckpoint* resume = nullptr);
    ~VtpSeriesWriter();
    // An error if the temporary folder could not be made (empty on success); checked by start.
    const std::string& open_error() const { return error_; }
    // As TrajectoryWriter's.
    std::string pause();
    void carry_on();
    // As TrajectoryWriter::finish: drains, writes the index, moves both into place.
    std::string finish();
    std::int64_t frames() const { return static_cast<std::int64_t>(series_.size()); }
    // Each frame written: its time and its file's digest (the checkpoint section).
    std::vector<VtpCheckpoint::Frame> written() const;

private:
    void loop();
    void discard();
    void take_up(const VtpCheckpoint& resume);
    std::filesystem::path dir_, index_, tmp_dir_, tmp_index_;
    BoundedQueue<Snapshot>& queue_;
    std::vector<std::pair<double, std::string>> series_;
    std::vector<PartDigest> digests_;  // of each frame's file, as series_
    std::string error_;  // the first failure; later frames are drained, not written
    std::thread thread_;
    bool resumed_;
    bool finished_ = false;
};

}  // namespace impulse::cli
