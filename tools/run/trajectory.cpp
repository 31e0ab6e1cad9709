#include "run/trajectory.h"

#include <cstdio>

namespace impulse::cli {

TrajectoryWriter::TrajectoryWriter(std::filesystem::path file, const Geometry& g,
                                   BoundedQueue<Snapshot>& queue)
    : file_(std::move(file)), geometry_(g), queue_(queue) {
    tmp_ = file_;
    tmp_ += ".tmp";
    out_.open(tmp_, std::ios::binary | std::ios::trunc);
    thread_ = std::thread([this] { loop(); });
}

TrajectoryWriter::~TrajectoryWriter() {
    if (!finished_) {
        queue_.close();
        if (thread_.joinable()) thread_.join();
        std::error_code ec;
        std::filesystem::remove(tmp_, ec);  // never leave a half-written file behind
    }
}

void TrajectoryWriter::loop() {
    const Vec2 L = geometry_.hi - geometry_.lo;
    char head[512];
    std::string frame;
    while (auto s = queue_.pop()) {
        frame.clear();
        frame += std::to_string(s->positions.size()) + "\n";
        std::snprintf(head, sizeof head,
                      "Lattice=\"%.9g 0.0 0.0 0.0 %.9g 0.0 0.0 0.0 1.0\" Origin=\"%.9g %.9g 0.0\" "
                      "Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1:class:I:1 "
                      "Time=%.12g Event=%lld pbc=\"%s\"\n",
                      L.x(), L.y(), geometry_.lo.x(), geometry_.lo.y(), s->t,
                      static_cast<long long>(s->event), geometry_.periodic ? "T T F" : "F F F");
        frame += head;
        char line[256];
        for (std::size_t i = 0; i < s->positions.size(); ++i) {
            std::snprintf(line, sizeof line, "D %.9g %.9g 0 %.9g %.9g 0 %.6g %d\n",
                          s->positions[i].x(), s->positions[i].y(), s->velocities[i].x(),
                          s->velocities[i].y(), s->radius, static_cast<int>(s->classes[i]));
            frame += line;
        }
        out_.write(frame.data(), static_cast<std::streamsize>(frame.size()));
        ++frames_;
    }
}

std::string TrajectoryWriter::finish() {
    queue_.close();
    if (thread_.joinable()) thread_.join();
    finished_ = true;
    out_.flush();
    const bool ok = static_cast<bool>(out_);
    out_.close();
    std::error_code ec;
    if (!ok) {
        std::filesystem::remove(tmp_, ec);
        return tmp_.string() + ": write failed (disk full?)";
    }
    std::filesystem::rename(tmp_, file_, ec);
    if (ec) return file_.string() + ": cannot rename into place: " + ec.message();
    return {};
}

}  // namespace impulse::cli
