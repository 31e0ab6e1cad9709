#include "run/trajectory.h"

#include <algorithm>
#include <cstdio>

namespace impulse::cli {

namespace {

// A snapshot without the last-impulse track (the bench's, say) writes 0 rather than nothing,
// so that every frame has the same columns.
float last_impulse(const Snapshot& s, std::size_t i) {
    return i < s.last_impulse.size() ? s.last_impulse[i] : 0.0f;
}

void append(std::string& out, const char* fmt, auto... args) {
    char buf[512];
    const int n = std::snprintf(buf, sizeof buf, fmt, args...);
    if (n > 0) out.append(buf, static_cast<std::size_t>(std::min(n, static_cast<int>(sizeof buf) - 1)));
}

}  // namespace

std::string xyz_frame(const Snapshot& s, const Geometry& g) {
    const Vec2 L = g.hi - g.lo;
    std::string frame = std::to_string(s.positions.size()) + "\n";
    append(frame,
           "Lattice=\"%.9g 0.0 0.0 0.0 %.9g 0.0 0.0 0.0 1.0\" Origin=\"%.9g %.9g 0.0\" "
           "Properties=species:S:1:pos:R:3:velo:R:3:momenta:R:3:masses:R:1:radius:R:1:class:I:1:"
           "last_impulse:R:1 Time=%.12g Event=%lld pbc=\"%s\"\n",
           L.x(), L.y(), g.lo.x(), g.lo.y(), s.t, static_cast<long long>(s.event),
           g.periodic ? "T T F" : "F F F");
    for (std::size_t i = 0; i < s.positions.size(); ++i) {
        const Vec2 p = s.positions[i], v = s.velocities[i];
        append(frame, "X %.9g %.9g 0 %.9g %.9g 0 %.9g %.9g 0 1 %.6g %d %.6g\n", p.x(), p.y(), v.x(), v.y(),
               v.x(), v.y(), s.radius, i < s.classes.size() ? static_cast<int>(s.classes[i]) : 0,
               static_cast<double>(last_impulse(s, i)));
    }
    return frame;
}

std::string vtp_file(const Snapshot& s) {
    const std::size_t n = s.positions.size();
    std::string f;
    f.reserve(n * 120 + 1024);
    f += "<?xml version=\"1.0\"?>\n"
         "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
         "<PolyData>\n<FieldData>\n";
    append(f, "<DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">%.12g</DataArray>\n", s.t);
    append(f, "<DataArray type=\"Int64\" Name=\"Event\" NumberOfTuples=\"1\" format=\"ascii\">%lld</DataArray>\n",
           static_cast<long long>(s.event));
    f += "</FieldData>\n";
    // One vertex cell per disk: without cells ParaView's Surface representation shows nothing.
    append(f, "<Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"%zu\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n", n, n);
    f += "<PointData Scalars=\"class\" Vectors=\"velocity\">\n";
    f += "<DataArray type=\"Float64\" Name=\"radius\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < n; ++i) append(f, "%.9g\n", s.radius);
    f += "</DataArray>\n<DataArray type=\"Int32\" Name=\"class\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < n; ++i) append(f, "%d\n", i < s.classes.size() ? static_cast<int>(s.classes[i]) : 0);
    f += "</DataArray>\n<DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < n; ++i) append(f, "%.9g %.9g 0\n", s.velocities[i].x(), s.velocities[i].y());
    f += "</DataArray>\n<DataArray type=\"Float32\" Name=\"last_impulse\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < n; ++i) append(f, "%.6g\n", static_cast<double>(last_impulse(s, i)));
    f += "</DataArray>\n</PointData>\n<Points>\n"
         "<DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < n; ++i) append(f, "%.9g %.9g 0\n", s.positions[i].x(), s.positions[i].y());
    f += "</DataArray>\n</Points>\n<Verts>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < n; ++i) append(f, "%zu\n", i);
    f += "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < n; ++i) append(f, "%zu\n", i + 1);
    f += "</DataArray>\n</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n";
    return f;
}

std::string pvd_file(const std::vector<std::pair<double, std::string>>& series) {
    std::string f = "<?xml version=\"1.0\"?>\n"
                    "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n";
    for (const auto& [t, file] : series)
        append(f, "<DataSet timestep=\"%.12g\" group=\"\" part=\"0\" file=\"%s\"/>\n", t, file.c_str());
    f += "</Collection>\n</VTKFile>\n";
    return f;
}

TrajectoryWriter::TrajectoryWriter(std::filesystem::path file, const Geometry& g, BoundedQueue<Snapshot>& queue,
                                   const XyzCheckpoint* resume)
    : file_(std::move(file)), geometry_(g), queue_(queue), resumed_(resume != nullptr) {
    tmp_ = file_;
    tmp_ += ".tmp";
    if (resume) {
        // Where the stopped run left it: under its temporary name (killed), or moved into place
        // (stopped by a signal, or finished and now continued); its end past the checkpoint goes.
        std::error_code ec;
        if (!std::filesystem::exists(tmp_, ec)) std::filesystem::rename(file_, tmp_, ec);
        if (!ec) std::filesystem::resize_file(tmp_, resume->written.size, ec);
        if (ec) error_ = tmp_.string() + ": cannot take up the trajectory: " + ec.message();
        out_.open(tmp_, std::ios::binary | std::ios::app);
        frames_ = resume->frames;
        written_ = resume->written;
    } else {
        out_.open(tmp_, std::ios::binary | std::ios::trunc);
    }
    if (error_.empty() && !out_) error_ = tmp_.string() + ": cannot open";
    thread_ = std::thread([this] { loop(); });
}

TrajectoryWriter::~TrajectoryWriter() {
    if (!finished_) {
        queue_.close();
        if (thread_.joinable()) thread_.join();
        // Never leave a half-written file behind; but a resumed run's file is its checkpoint's
        // too, which can resume again.
        std::error_code ec;
        if (!resumed_) std::filesystem::remove(tmp_, ec);
    }
}

void TrajectoryWriter::loop() {
    while (auto s = queue_.pop()) {
        const std::string frame = xyz_frame(*s, geometry_);
        out_.write(frame.data(), static_cast<std::streamsize>(frame.size()));
        written_.hash = digest_more(written_.hash, frame.data(), frame.size());
        written_.size += frame.size();
        ++frames_;
    }
}

std::string TrajectoryWriter::pause() {
    queue_.close();
    if (thread_.joinable()) thread_.join();
    out_.flush();
    if (!out_) return tmp_.string() + ": write failed (disk full?)";
    return {};
}

void TrajectoryWriter::carry_on() {
    queue_.reopen();
    thread_ = std::thread([this] { loop(); });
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

VtpSeriesWriter::VtpSeriesWriter(std::filesystem::path dir, std::filesystem::path index,
                                 BoundedQueue<Snapshot>& queue, const VtpCheckpoint* resume)
    : dir_(std::move(dir)), index_(std::move(index)), queue_(queue), resumed_(resume != nullptr) {
    tmp_dir_ = dir_;
    tmp_dir_ += ".tmp";
    tmp_index_ = index_;
    tmp_index_ += ".tmp";
    if (resume) {
        take_up(*resume);
    } else {
        std::error_code ec;
        std::filesystem::remove_all(tmp_dir_, ec);  // a previous run's leftovers (killed with -9)
        if (!std::filesystem::create_directories(tmp_dir_, ec) || ec)
            error_ = tmp_dir_.string() + ": cannot create: " + (ec ? ec.message() : "exists");
    }
    // The thread runs even after a failure: it must drain the queue, or the engine would wait.
    thread_ = std::thread([this] { loop(); });
}

// The series as a stopped run left it, under its temporary name again (killed: still there;
// stopped by a signal, or finished and now continued: moved into place, with an index that goes
// until the end), less the frames written after the checkpoint.
void VtpSeriesWriter::take_up(const VtpCheckpoint& resume) {
    std::error_code ec;
    if (!std::filesystem::is_directory(tmp_dir_, ec)) std::filesystem::rename(dir_, tmp_dir_, ec);
    if (ec) {
        error_ = dir_.string() + ": cannot take up the trajectory: " + ec.message();
        return;
    }
    std::filesystem::remove(index_, ec);
    std::filesystem::remove(tmp_index_, ec);
    const std::size_t n = resume.frames.size();
    std::vector<std::filesystem::path> later;
    for (const auto& e : std::filesystem::directory_iterator(tmp_dir_, ec)) {
        const std::string name = e.path().filename().string();
        std::size_t k = 0;
        char tail = 0;
        if (std::sscanf(name.c_str(), "frame_%zu.vt%c", &k, &tail) == 2 && k >= n) later.push_back(e.path());
    }
    for (const auto& f : later) std::filesystem::remove(f, ec);
    for (std::size_t k = 0; k < n; ++k) {
        series_.emplace_back(resume.frames[k].time, dir_.filename().string() + "/" + vtp_frame_name(k));
        digests_.push_back(resume.frames[k].file);
    }
}

VtpSeriesWriter::~VtpSeriesWriter() {
    if (!finished_) {
        queue_.close();
        if (thread_.joinable()) thread_.join();
        if (!resumed_) discard();  // never leave a half-written series behind (as TrajectoryWriter)
    }
}

void VtpSeriesWriter::discard() {
    std::error_code ec;
    std::filesystem::remove_all(tmp_dir_, ec);
    std::filesystem::remove(tmp_index_, ec);
}

void VtpSeriesWriter::loop() {
    while (auto s = queue_.pop()) {
        if (!error_.empty()) continue;
        const std::string name = vtp_frame_name(series_.size());
        const std::string text = vtp_file(*s);
        std::ofstream out(tmp_dir_ / name, std::ios::binary | std::ios::trunc);
        out.write(text.data(), static_cast<std::streamsize>(text.size()));
        out.close();
        if (!out) {
            error_ = (tmp_dir_ / name).string() + ": write failed (disk full?)";
            continue;
        }
        series_.emplace_back(s->t, dir_.filename().string() + "/" + name);
        digests_.push_back({text.size(), digest_more(kDigestStart, text.data(), text.size())});
    }
}

std::string VtpSeriesWriter::pause() {
    queue_.close();
    if (thread_.joinable()) thread_.join();
    return error_;
}

void VtpSeriesWriter::carry_on() {
    queue_.reopen();
    thread_ = std::thread([this] { loop(); });
}

std::vector<VtpCheckpoint::Frame> VtpSeriesWriter::written() const {
    std::vector<VtpCheckpoint::Frame> v;
    for (std::size_t k = 0; k < series_.size(); ++k) v.push_back({series_[k].first, digests_[k]});
    return v;
}

std::string VtpSeriesWriter::finish() {
    queue_.close();
    if (thread_.joinable()) thread_.join();
    finished_ = true;
    if (!error_.empty()) {
        discard();
        return error_;
    }
    {
        const std::string text = pvd_file(series_);
        std::ofstream out(tmp_index_, std::ios::binary | std::ios::trunc);
        out.write(text.data(), static_cast<std::streamsize>(text.size()));
        out.close();
        if (!out) {
            discard();
            return tmp_index_.string() + ": write failed (disk full?)";
        }
    }
    // The folder first, then the index that names its files: a reader never finds an index
    // pointing into a folder that is not there.
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);  // an earlier run's series in the same folder
    std::filesystem::rename(tmp_dir_, dir_, ec);
    if (ec) {
        const std::string why = dir_.string() + ": cannot rename into place: " + ec.message();
        discard();
        return why;
    }
    std::filesystem::rename(tmp_index_, index_, ec);
    if (ec) {
        const std::string why = index_.string() + ": cannot rename into place: " + ec.message();
        std::filesystem::remove_all(dir_, ec);
        std::filesystem::remove(tmp_index_, ec);
        return why;
    }
    return {};
}

}  // namespace impulse::cli
