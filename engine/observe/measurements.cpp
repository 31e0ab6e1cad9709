#include "observe/measurements.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "engine.h"

namespace impulse {

namespace {

constexpr Bins kSpeedUnits{false, 0, 8, 200};  // speeds in units of the provisional mean speed
constexpr int kPerBin = 512;                   // fine bins (at least) in each reported bin of P(I)

// Maximum-likelihood exponent a of P(i) ~ i^a on [lo, hi] from n samples whose mean ln i is
// mean_ln: E_a[ln i] = d ln Z / da with Z = (hi^u - lo^u) / u, u = a + 1, rising in a; the
// likelihood equation is E_a[ln i] = mean_ln, solved by bisection on (-0.999, 10); the error is
// 1 / sqrt(n Var_a[ln i]). Leaves slope and error alone when n < 10 or there is no root.
void power_law_fit(double lo, double hi, double n, double mean_ln, double& slope, double& error) {
    if (n < 10) return;
    auto mean_log = [&](double a) {
        const double u = a + 1, la = std::log(lo), lb = std::log(hi);
        if (std::fabs(u) < 1e-9) return 0.5 * (la + lb);
        const double pa = std::pow(lo, u), pb = std::pow(hi, u);
        return (pb * (u * lb - 1) - pa * (u * la - 1)) / (u * (pb - pa));
    };
    double a0 = -0.999, a1 = 10;
    if (!(mean_log(a0) < mean_ln && mean_log(a1) > mean_ln)) return;
    for (int it = 0; it < 200; ++it) {
        const double m = 0.5 * (a0 + a1);
        (mean_log(m) < mean_ln ? a0 : a1) = m;
    }
    slope = 0.5 * (a0 + a1);
    const double h = 1e-4;
    const double var = (mean_log(slope + h) - mean_log(slope - h)) / (2 * h);
    error = var > 0 ? 1 / std::sqrt(n * var) : 0;
}

// Which approach speeds the model's P(v) is to be fitted to (by the application, see
// fit_on_rare_on_frequent): the rare-on-frequent ones, or all of them when fewer than 1000 rare
// disks hit a frequent one.
void choose_speed_fit(MeasureResults& r, double n_mixed) { r.fit_on_rare_on_frequent = n_mixed >= 1000; }

// The fixed-size arrays (fine histograms, base blocks) are all zeros during the warm-up: a
// checkpoint then holds each as its size and the slice between its first and last non-zero
// element (bit patterns, so a -0.0 would be kept), so that a short run's checkpoint is small.
// Once streaming, they are written whole, so that the checkpoint's size stays the same however
// long the run.
template <class T>
bool is_zero(const T& x) {
    static const T zero{};
    return std::memcmp(&x, &zero, sizeof(T)) == 0;
}
template <class T>
void save_trimmed(CheckpointWriter& out, const std::vector<T>& v, bool trim) {
    std::size_t lo = 0, hi = v.size();
    while (trim && lo < hi && is_zero(v[lo])) ++lo;
    while (trim && hi > lo && is_zero(v[hi - 1])) --hi;
    out.pod(static_cast<std::uint64_t>(v.size()));
    out.pod(static_cast<std::uint64_t>(lo));
    out.vec(std::vector<T>(v.begin() + static_cast<std::ptrdiff_t>(lo), v.begin() + static_cast<std::ptrdiff_t>(hi)));
}
template <class T>
void load_trimmed(CheckpointReader& in, std::vector<T>& v, const char* what) {
    std::uint64_t size = 0, lo = 0;
    in.pod(size);
    in.pod(lo);
    std::vector<T> slice;
    in.vec(slice);
    if (size != v.size() || lo > size || slice.size() > size - lo)
        throw CheckpointError(std::string("checkpoint: measurements with other ") + what);
    std::fill(v.begin(), v.end(), T{});
    std::copy(slice.begin(), slice.end(), v.begin() + static_cast<std::ptrdiff_t>(lo));
}

}  // namespace

Measurements::Measurements(const MeasureConfig& c, std::size_t disks)
    : cfg_(c), disks_(disks), ratio_lo_(c.i_min * 2.0 / 3.0), ratio_hi_(c.i_min * 4.0 / 3.0), frequent_(disks, 0),
      cluster_count_(2, 0), window_sums_(4 * kBlocks, 0.0) {
    // Everything of a fixed size is allocated (and touched) here: the memory a run uses does not
    // depend on its length, and nothing is allocated while it runs.
    if (cfg_.impulses) {
        disk_.reserve(static_cast<std::size_t>(kWarmup));
        wall_impulse_.reserve(static_cast<std::size_t>(kWarmup));
        wall_at_.reserve(static_cast<std::size_t>(kWarmup));
        const std::size_t b = static_cast<std::size_t>(cfg_.bins.count);
        off_ratio_ = 3 * b;
        off_speed_ = off_ratio_ + 3 * (RatioBuilder::kBins + 1);
        off_mixed_ = off_speed_ + kSpeedBins;
        off_wall_ = off_mixed_ + kSpeedBins;
        count_width_ = off_wall_ + b;
        // Fine bins: kPerBin in each reported bin (P(I) and the ratio's peak-search bins of 0.02
        // <I>; speeds; wall impulses in their own units), at least 2^-13 (impulses) of the value.
        const Bins ratio_bins{false, 0, RatioBuilder::kBins * RatioBuilder::kWidth, RatioBuilder::kBins};
        for (auto& h : part_) h = FineHistogram(13, {cfg_.bins, ratio_bins}, kPerBin);
        speed_all_ = FineHistogram(11, {kSpeedUnits}, kPerBin / 2);
        speed_mixed_ = FineHistogram(11, {kSpeedUnits}, kPerBin / 2);
        wall_ = FineHistogram(12, {cfg_.bins}, kPerBin / 2);
        const Bins& pb = cfg_.bins;
        p_index_ = {pb.log, pb.lo, pb.hi, pb.log ? pb.count / std::log(pb.hi / pb.lo) : pb.count / (pb.hi - pb.lo), pb.count - 1};
        speed_index_ = {false, kSpeedUnits.lo, kSpeedUnits.hi, kSpeedUnits.count / (kSpeedUnits.hi - kSpeedUnits.lo),
                        kSpeedUnits.count - 1};
        block_sums_.assign(2 * kBlocks * kDoubles, 0.0);
        block_counts_.assign(2 * kBlocks * count_width_, 0);
    }
}

void Measurements::on_window(const Window& w) {
    const double dt = w.t_end - w.t_begin;
    std::int64_t n = 0;
    for (const auto& r : w.records) n += r.kind != CollisionKind::SieveExit;
    time_ += dt;
    collisions_ += n;
    ++windows_;
    const double tau_bar = collisions_ > 0 ? time_ / static_cast<double>(collisions_) : 0;
    // By count, the window's duration is replaced by its collisions times tau_bar, so the
    // threshold is a fixed number of collisions: n_i > n / factor.
    const double dt_rule = cfg_.frequent_by_count ? static_cast<double>(n) * tau_bar : dt;
    frequent_ = classify_frequent(collisions_per_disk(w.records, disks_), dt_rule, tau_bar,
                                  cfg_.frequent_factor);
    std::int64_t nf = 0;
    for (auto f : frequent_) nf += f;
    frequent_sum_ += static_cast<double>(nf) / static_cast<double>(disks_);

    if (cfg_.impulses) {
        for (const auto& r : w.records) {
            const bool wall = r.kind == CollisionKind::Wall || r.kind == CollisionKind::SieveReflect;
            // Exact sums of every collision, warm-up included (whose samples are kept as float).
            if (r.kind == CollisionKind::Disk) {
                ++n_disk_;
                sum_impulse_ += r.impulse;
                sum_speed_ += r.normal_speed;
            } else if (wall) {
                ++n_wall_;
                sum_wall_ += r.impulse;
            }
            if (streaming_) {
                if (r.kind == CollisionKind::Disk)
                    stream_disk(r.impulse, r.normal_speed, attribute(r, frequent_));
                else if (wall)
                    stream_wall(r.impulse);
                continue;
            }
            if (r.kind == CollisionKind::Disk) {
                disk_.push_back({static_cast<float>(r.impulse), static_cast<float>(r.normal_speed),
                                 attribute(r, frequent_)});
            } else if (wall) {
                wall_impulse_.push_back(r.impulse);
                wall_at_.push_back(static_cast<std::int64_t>(disk_.size()));
            }
            if (static_cast<std::int64_t>(disk_.size()) >= kWarmup ||
                static_cast<std::int64_t>(wall_impulse_.size()) >= kWarmup)
                end_warmup();
        }
    }
    if (cfg_.clusters) {
        std::vector<std::vector<std::uint32_t>> clusters;
        if (cfg_.link_by_contact) {
            std::vector<Vec2> pos(disks_);
            for (std::size_t i = 0; i < disks_; ++i)
                if (frequent_[i]) pos[i] = w.engine.position(i);
            clusters = find_clusters_by_contact(pos, frequent_, cfg_.contact_distance);
        } else {
            clusters = find_clusters(w.records, frequent_);
        }
        double sum = 0;
        for (const auto& c : clusters) {
            const std::size_t s = c.size();
            if (cluster_count_.size() <= s) cluster_count_.resize(s + 1, 0);
            ++cluster_count_[s];
            sum += static_cast<double>(s);
            if (s >= 3) {
                std::vector<Vec2> p;
                p.reserve(s);
                for (auto i : c) p.push_back(w.engine.position(i));
                aspect_sum_ += cluster_aspect(p);
                ++aspect_n_;
            }
        }
        if (!clusters.empty()) {
            // (mean S) times clusters, as the per-window series was once kept.
            const double nc = static_cast<double>(clusters.size());
            const std::size_t row = window_rows_;
            window_sums_[2 * row] += sum / nc * nc;
            window_sums_[2 * row + 1] += nc;
            if (++windows_in_block_ == windows_per_block_) {
                windows_in_block_ = 0;
                if (++window_rows_ == 2 * kBlocks) {
                    for (std::size_t k = 0; k < kBlocks; ++k)
                        for (std::size_t c = 0; c < 2; ++c)
                            window_sums_[2 * k + c] = window_sums_[4 * k + c] + window_sums_[4 * k + 2 + c];
                    std::fill(window_sums_.begin() + 2 * kBlocks, window_sums_.end(), 0.0);
                    window_rows_ = kBlocks;
                    windows_per_block_ *= 2;
                }
            }
        }
    }
}

MeasureResults Measurements::results() const {
    MeasureResults r;
    r.tau_bar = collisions_ > 0 ? time_ / static_cast<double>(collisions_) : 0;
    r.frequent_fraction = windows_ > 0 ? frequent_sum_ / static_cast<double>(windows_) : 0;
    if (cfg_.impulses) {
        if (streaming_)
            results_streamed(r);
        else
            results_exact(r);
    }
    if (cfg_.clusters) {
        r.cluster_count = cluster_count_;
        double n = 0, s = 0;
        for (std::size_t k = 1; k < cluster_count_.size(); ++k) {
            n += static_cast<double>(cluster_count_[k]);
            s += static_cast<double>(k) * static_cast<double>(cluster_count_[k]);
        }
        r.mean_cluster = n > 0 ? s / n : 0;
        r.s_max = smax_from_mean(r.mean_cluster);
        r.cluster_aspect = aspect_n_ > 0 ? aspect_sum_ / static_cast<double>(aspect_n_) : 0;
        r.aspect_clusters = aspect_n_;
        // Error of S_max: blocked jackknife over (blocks of) windows of (sum S, clusters), the
        // estimator applied to each replica's <S>. Up to 2 kBlocks windows with clusters, one
        // window a block (as when every window was kept).
        const std::size_t rows = window_rows_ + (windows_in_block_ > 0 ? 1 : 0);
        const std::span<const double> sums(window_sums_.data(), 2 * rows);
        const auto smax_of = [](std::span<const double> x) { return x[1] > 0 ? smax_from_mean(x[0] / x[1]) : std::nan(""); };
        const BlockedEstimate e = blocked_jackknife(sums, 2, smax_of);
        r.s_max_error = e.error;
        r.s_max_error_plateau = e.plateau;
        r.s_max_halves = compare_halves(sums, 2, smax_of);
    }
    return r;
}

// The samples of a run that ended within its warm-up, exactly as when every sample was kept.
void Measurements::results_exact(MeasureResults& r) const {
    if (!disk_.empty()) {
        // Pass 1: means and the size of each part (for batch assignment); pass 2 streams every
        // sample into its histograms and ratios, copying nothing.
        std::int64_t part_n[3] = {0, 0, 0};
        exact_means(r, part_n);
        exact_small_impulses(r);
        exact_histograms(r, part_n);
    }
    if (r.mean_impulse > 0) exact_every_collision(r);
    if (!wall_impulse_.empty()) exact_wall(r);
}

void Measurements::exact_means(MeasureResults& r, std::int64_t part_n[3]) const {
    double sum = 0, vs = 0;
    // <I> and its blocked error from base blocks of the samples in time order (sum I, count).
    constexpr std::size_t kParts = HistogramBuilder::kBaseBlocks;
    std::vector<double> impulse_sums(2 * kParts, 0);
    for (std::size_t k = 0; k < disk_.size(); ++k) {
        const auto& d = disk_[k];
        sum += d.impulse;
        vs += d.speed;
        const std::size_t b = k * kParts / disk_.size();
        impulse_sums[2 * b] += d.impulse;
        impulse_sums[2 * b + 1] += 1;
    }
    r.disk_collisions = static_cast<std::int64_t>(disk_.size());
    r.mean_impulse = sum / static_cast<double>(disk_.size());
    const auto mean_of = [](std::span<const double> s) { return s[1] > 0 ? s[0] / s[1] : std::nan(""); };
    r.mean_impulse_error = blocked_jackknife(impulse_sums, 2, mean_of).error;
    r.mean_impulse_halves = compare_halves(impulse_sums, 2, mean_of);
    r.mean_speed = vs / static_cast<double>(disk_.size());
    std::int64_t nonzero = 0;
    for (const auto& d : disk_)
        if (d.impulse / r.mean_impulse >= 1e-12) {
            ++nonzero;
            ++part_n[static_cast<int>(d.attribution)];
        }
    r.zero_impulses = r.disk_collisions - nonzero;
}

void Measurements::exact_small_impulses(MeasureResults& r) const {
    // Small impulses: the threshold fractions, and the exponent a of P(i) ~ i^a on
    // [lo, hi] by maximum likelihood on the raw samples (power_law_fit; a fit to binned
    // log densities is biased where bins are sparse: empty ones must be dropped).
    const double lo = 1e-3, hi = 3e-2;
    std::int64_t below[4] = {0, 0, 0, 0}, n_in = 0;
    double sum_log = 0;
    for (const auto& d : disk_) {
        const double i = d.impulse / r.mean_impulse;
        for (int k = 0; k < 4; ++k) below[k] += i < MeasureResults::kSmallThresholds[k];
        if (i >= lo && i < hi) {
            ++n_in;
            sum_log += std::log(i);
        }
    }
    for (int k = 0; k < 4; ++k) r.fraction_below[k] = static_cast<double>(below[k]) / static_cast<double>(r.disk_collisions);
    if (n_in > 0)
        power_law_fit(lo, hi, static_cast<double>(n_in), sum_log / static_cast<double>(n_in), r.small_slope,
                      r.small_slope_error);
}

void Measurements::exact_histograms(MeasureResults& r, const std::int64_t part_n[3]) const {
    const std::int64_t nonzero = r.disk_collisions - r.zero_impulses;  // impulses of 1e-12 <I> and more
    HistogramBuilder all(cfg_.bins, nonzero);
    std::vector<HistogramBuilder> parts;
    std::vector<RatioBuilder> part_ratio;
    for (int p = 0; p < 3; ++p) {
        parts.emplace_back(cfg_.bins, part_n[p]);
        part_ratio.emplace_back(cfg_.i_min, part_n[p]);
    }
    RatioBuilder ratio(cfg_.i_min, nonzero);
    const Bins vb{false, 0, 8 * r.mean_speed, 200};
    HistogramBuilder speed(vb, r.disk_collisions);
    HistogramBuilder mixed(vb, part_n[static_cast<int>(Attribution::Mixed)]);
    std::int64_t n_mixed = 0;
    for (const auto& d : disk_) {
        speed.add(d.speed);
        const int p = static_cast<int>(d.attribution);
        if (d.attribution == Attribution::Mixed) {
            mixed.add(d.speed);
            ++n_mixed;
        }
        const double i = d.impulse / r.mean_impulse;
        if (i < 1e-12) continue;
        all.add(i);
        parts[p].add(i);
        ratio.add(i);
        part_ratio[p].add(i);
    }
    const double n = static_cast<double>(nonzero);
    r.p_all = all.finish(n);
    r.p_rare = parts[0].finish(n);
    r.p_mixed = parts[1].finish(n);
    r.p_frequent = parts[2].finish(n);
    r.ratio = ratio.finish();
    r.ratio_halves = ratio.halves();
    r.ratio_rare = part_ratio[0].finish();
    r.ratio_frequent = part_ratio[2].finish();
    r.speed_all = speed.finish(static_cast<double>(r.disk_collisions));
    r.speed_rare_on_frequent = mixed.finish(static_cast<double>(n_mixed));
    choose_speed_fit(r, static_cast<double>(n_mixed));
}

void Measurements::exact_every_collision(MeasureResults& r) const {
    // Every collision's impulse in units of the disk-disk <I>.
    std::vector<double> count(static_cast<std::size_t>(cfg_.bins.count), 0);
    std::int64_t n = 0;
    auto add = [&](double I) {
        ++n;
        const double i = I / r.mean_impulse;
        if (!(i >= cfg_.bins.lo) || !(i < cfg_.bins.hi)) return;
        const double f = cfg_.bins.log ? std::log(i / cfg_.bins.lo) / std::log(cfg_.bins.hi / cfg_.bins.lo)
                                       : (i - cfg_.bins.lo) / (cfg_.bins.hi - cfg_.bins.lo);
        count[static_cast<std::size_t>(std::min(cfg_.bins.count - 1, static_cast<int>(f * cfg_.bins.count)))] += 1;
    };
    for (const auto& d : disk_) add(d.impulse);
    for (double I : wall_impulse_) add(I);
    Histogram& h = r.p_every;
    h.bins = cfg_.bins;
    h.samples = n;
    h.count = count;
    for (int k = 0; k < cfg_.bins.count; ++k) {
        const double a = cfg_.bins.edge(k), b = cfg_.bins.edge(k + 1);
        h.centre.push_back(cfg_.bins.log ? std::sqrt(a * b) : 0.5 * (a + b));
        h.density.push_back(count[k] / (static_cast<double>(n) * (b - a)));
        h.error.push_back(std::sqrt(count[k]) / (static_cast<double>(n) * (b - a)));
    }
}

void Measurements::exact_wall(MeasureResults& r) const {
    double sum = 0;
    for (double I : wall_impulse_) sum += I;
    r.mean_wall_impulse = sum / static_cast<double>(wall_impulse_.size());
    std::vector<double> i;
    i.reserve(wall_impulse_.size());
    for (double I : wall_impulse_) i.push_back(I / r.mean_wall_impulse);
    r.p_wall = histogram(i, cfg_.bins, static_cast<double>(i.size()));
}

}  // namespace impulse

namespace impulse {
void Measurements::classify(Snapshot& s) const {
    for (std::size_t i = 0; i < s.classes.size() && i < frequent_.size(); ++i)
        if (s.classes[i] != DiskClass::Parked)
            s.classes[i] = frequent_[i] ? DiskClass::Frequent : DiskClass::Rare;
}
}  // namespace impulse

namespace impulse {

void Measurements::save(CheckpointWriter& out) const {
    out.section("measurements.v3");
    out.pod(static_cast<std::uint64_t>(disks_));
    out.pod(time_);
    out.pod(collisions_);
    out.pod(windows_);
    out.pod(frequent_sum_);
    out.vec(frequent_);
    out.vec(disk_);
    out.vec(wall_impulse_);
    out.vec(wall_at_);
    out.pod(static_cast<std::uint8_t>(streaming_));
    out.pod(scale_);
    out.pod(speed_scale_);
    out.pod(wall_scale_);
    out.pod(n_disk_);
    out.pod(n_part_);
    out.pod(n_wall_);
    out.pod(sum_impulse_);
    out.pod(sum_speed_);
    out.pod(sum_wall_);
    for (const FineHistogram* h : {&part_[0], &part_[1], &part_[2], &speed_all_, &speed_mixed_, &wall_}) {
        out.pod(h->scale());
        out.pod(h->zeros());
        save_trimmed(out, h->fine(), !streaming_);
        save_trimmed(out, h->coarse(), !streaming_);
    }
    out.pod(block_length_);
    out.pod(in_block_);
    out.pod(block_);
    save_trimmed(out, block_sums_, !streaming_);
    save_trimmed(out, block_counts_, !streaming_);
    out.vec(cluster_count_);
    out.pod(windows_per_block_);
    out.pod(windows_in_block_);
    out.pod(static_cast<std::uint64_t>(window_rows_));
    out.vec(window_sums_);
    out.pod(aspect_sum_);
    out.pod(aspect_n_);
}

void Measurements::load(CheckpointReader& in) {
    in.section("measurements.v3");
    std::uint64_t n = 0;
    in.pod(n);
    if (n != disks_) throw CheckpointError("checkpoint: measurements for another number of disks");
    in.pod(time_);
    in.pod(collisions_);
    in.pod(windows_);
    in.pod(frequent_sum_);
    in.vec(frequent_);
    // The warm-up buffers keep their room (kWarmup): nothing grows once the run goes on.
    in.vec(disk_);
    in.vec(wall_impulse_);
    in.vec(wall_at_);
    if (cfg_.impulses) {
        disk_.reserve(static_cast<std::size_t>(kWarmup));
        wall_impulse_.reserve(static_cast<std::size_t>(kWarmup));
        wall_at_.reserve(static_cast<std::size_t>(kWarmup));
    }
    std::uint8_t streaming = 0;
    in.pod(streaming);
    streaming_ = streaming != 0;
    in.pod(scale_);
    in.pod(speed_scale_);
    in.pod(wall_scale_);
    inv_scale_ = 1 / scale_;
    inv_speed_scale_ = 1 / speed_scale_;
    inv_wall_scale_ = 1 / wall_scale_;
    in.pod(n_disk_);
    in.pod(n_part_);
    in.pod(n_wall_);
    in.pod(sum_impulse_);
    in.pod(sum_speed_);
    in.pod(sum_wall_);
    for (FineHistogram* h : {&part_[0], &part_[1], &part_[2], &speed_all_, &speed_mixed_, &wall_}) {
        double scale = 0;
        in.pod(scale);
        if (streaming_) h->place(scale);  // the layout the counts were made in
        in.pod(h->zeros());
        load_trimmed(in, h->fine(), "histograms");
        load_trimmed(in, h->coarse(), "histograms");
    }
    const std::size_t sums = block_sums_.size(), counts = block_counts_.size(), windows = window_sums_.size();
    in.pod(block_length_);
    in.pod(in_block_);
    in.pod(block_);
    load_trimmed(in, block_sums_, "blocks");
    load_trimmed(in, block_counts_, "blocks");
    in.vec(cluster_count_);
    in.pod(windows_per_block_);
    in.pod(windows_in_block_);
    std::uint64_t rows = 0;
    in.pod(rows);
    window_rows_ = static_cast<std::size_t>(rows);
    in.vec(window_sums_);
    in.pod(aspect_sum_);
    in.pod(aspect_n_);
    if (block_sums_.size() != sums || block_counts_.size() != counts || window_sums_.size() != windows ||
        window_rows_ >= 2 * kBlocks || (streaming_ && (block_ >= 2 * kBlocks || block_length_ <= 0)))
        throw CheckpointError("checkpoint: measurements with other bins or blocks");
}

std::uint64_t Measurements::accumulator_bytes() const {
    std::uint64_t b = block_sums_.size() * sizeof(double) + block_counts_.size() * sizeof(std::uint32_t) +
                      window_sums_.size() * sizeof(double);
    for (const FineHistogram* h : {&part_[0], &part_[1], &part_[2], &speed_all_, &speed_mixed_, &wall_}) b += h->bytes();
    return b;
}


void Measurements::end_warmup() {
    streaming_ = true;
    double si = 0, sv = 0, sw = 0;
    for (const auto& d : disk_) {
        si += d.impulse;
        sv += d.speed;
    }
    for (double I : wall_impulse_) sw += I;
    const double nd = static_cast<double>(disk_.size()), nw = static_cast<double>(wall_impulse_.size());
    scale_ = nd > 0 ? si / nd : 0;
    speed_scale_ = nd > 0 ? sv / nd : 0;
    wall_scale_ = nw > 0 ? sw / nw : 0;
    if (!(scale_ > 0) || !std::isfinite(scale_)) scale_ = wall_scale_ > 0 && std::isfinite(wall_scale_) ? wall_scale_ : 1;
    if (!(speed_scale_ > 0) || !std::isfinite(speed_scale_)) speed_scale_ = 1;
    if (!(wall_scale_ > 0) || !std::isfinite(wall_scale_)) wall_scale_ = scale_;
    inv_scale_ = 1 / scale_;
    inv_speed_scale_ = 1 / speed_scale_;
    inv_wall_scale_ = 1 / wall_scale_;
    for (auto& h : part_) h.place(scale_);
    speed_all_.place(speed_scale_);
    speed_mixed_.place(speed_scale_);
    wall_.place(wall_scale_);
    block_length_ = kWarmup / static_cast<std::int64_t>(kBlocks);
    // The warm-up replayed in time order (each wall impulse after the disk-disk collisions that
    // preceded it).
    std::size_t w = 0;
    for (std::size_t k = 0; k < disk_.size(); ++k) {
        for (; w < wall_impulse_.size() && wall_at_[w] <= static_cast<std::int64_t>(k); ++w) stream_wall(wall_impulse_[w]);
        stream_disk(disk_[k].impulse, disk_[k].speed, disk_[k].attribution);
    }
    for (; w < wall_impulse_.size(); ++w) stream_wall(wall_impulse_[w]);
    disk_.clear();  // the room stays: the memory does not change with the run's length
    wall_impulse_.clear();
    wall_at_.clear();
}

// Inlined into on_window (once per disk-disk collision; a call cost ~15 instructions of ~150) and
// end_warmup.
[[gnu::always_inline]] inline void Measurements::stream_disk(double impulse, double speed, Attribution a) {
    const auto p = static_cast<std::size_t>(a);
    // Everything read from members first: the stores through d and c below could alias them, and
    // they would be loaded again after each.
    const double i = impulse * inv_scale_, vs = speed * inv_speed_scale_, r_lo = ratio_lo_, r_hi = ratio_hi_;
    const int k = i >= 1e-12 ? p_index_(i) : -1, v = speed_index_(vs);
    const std::size_t nb = static_cast<std::size_t>(cfg_.bins.count), off_ratio = off_ratio_,
                      off_speed = off_speed_, off_mixed = off_mixed_;
    double* d = &block_sums_[block_ * kDoubles];
    std::uint32_t* c = &block_counts_[block_ * count_width_];
    part_[p].add(impulse);
    speed_all_.add(speed);
    ++n_part_[p];
    d[kN] += 1;
    d[kSumI] += impulse;
    if (i >= 1e-12) {
        d[kNonzero0 + p] += 1;
        if (k >= 0) ++c[p * nb + static_cast<std::size_t>(k)];
        std::uint32_t* ratio = c + off_ratio + p * (RatioBuilder::kBins + 1);
        if (i >= r_lo && i < r_hi) ++ratio[0];
        if (i < RatioBuilder::kBins * RatioBuilder::kWidth) {
            const int q = static_cast<int>(i * (1 / RatioBuilder::kWidth));
            if (q < RatioBuilder::kBins) ++ratio[1 + q];
        }
    }
    if (v >= 0) ++c[off_speed + static_cast<std::size_t>(v)];
    if (a == Attribution::Mixed) {
        speed_mixed_.add(speed);
        d[kMixed] += 1;
        if (v >= 0) ++c[off_mixed + static_cast<std::size_t>(v)];
    }
    if (++in_block_ == block_length_) next_block();
}

void Measurements::stream_wall(double impulse) {
    const int k = p_index_(impulse * inv_wall_scale_);
    wall_.add(impulse);
    block_sums_[block_ * kDoubles + kWalls] += 1;
    if (k >= 0) ++block_counts_[block_ * count_width_ + off_wall_ + static_cast<std::size_t>(k)];
}

// A block is full: start the next; when all 2 kBlocks are full, neighbours merge pairwise into
// kBlocks blocks of twice the length. (Counts are 32-bit: blocks of up to 4e9 collisions, runs of
// up to 1e12 disk-disk collisions.)
void Measurements::next_block() {
    in_block_ = 0;
    if (++block_ < 2 * kBlocks) return;
    for (std::size_t k = 0; k < kBlocks; ++k) {
        for (std::size_t c = 0; c < kDoubles; ++c)
            block_sums_[k * kDoubles + c] = block_sums_[2 * k * kDoubles + c] + block_sums_[(2 * k + 1) * kDoubles + c];
        for (std::size_t c = 0; c < count_width_; ++c)
            block_counts_[k * count_width_ + c] =
                block_counts_[2 * k * count_width_ + c] + block_counts_[(2 * k + 1) * count_width_ + c];
    }
    std::fill(block_sums_.begin() + static_cast<std::ptrdiff_t>(kBlocks * kDoubles), block_sums_.end(), 0.0);
    std::fill(block_counts_.begin() + static_cast<std::ptrdiff_t>(kBlocks * count_width_), block_counts_.end(), 0u);
    block_ = kBlocks;
    block_length_ *= 2;
}

namespace {

Histogram make_histogram(const Bins& bins, std::vector<double> count, double norm, std::int64_t samples) {
    Histogram h;
    h.bins = bins;
    h.samples = samples;
    const int n = bins.count;
    h.centre.resize(n);
    h.density.assign(n, 0);
    h.error.assign(n, 0);
    for (int k = 0; k < n; ++k) {
        const double a = bins.edge(k), b = bins.edge(k + 1);
        h.centre[k] = bins.log ? std::sqrt(a * b) : 0.5 * (a + b);
        if (norm > 0) h.density[k] = count[k] / (norm * (b - a));
    }
    h.count = std::move(count);
    return h;
}

// Counts in `bins` scaled by `unit` from fine histograms, values below `floor` units left out.
std::vector<double> rebin(const Bins& bins, double unit, std::initializer_list<const FineHistogram*> from,
                          double floor = 0) {
    std::vector<double> edges(static_cast<std::size_t>(bins.count) + 1);
    for (int k = 0; k <= bins.count; ++k) edges[k] = std::max(bins.edge(k), floor) * unit;
    std::vector<double> count(static_cast<std::size_t>(bins.count), 0.0);
    for (const FineHistogram* h : from) {
        const std::vector<double> f = h->below(edges);
        for (int k = 0; k < bins.count; ++k) count[k] += std::max(0.0, f[k + 1] - f[k]);
    }
    return count;
}

// Blocked errors of a histogram whose values were rebinned: per bin, the blocked relative error
// of (its count / m) over the base blocks, counted in provisional units (count_s(b, k)), scaled
// by sqrt(provisional count / final count). Only with at least min_samples samples (as before).
template <class C>
void block_errors(Histogram& h, std::size_t rows, C count_s, const std::vector<double>& m, double min_samples) {
    if (static_cast<double>(h.samples) < min_samples) return;
    std::vector<double> pc(rows + 1, 0.0), pm(rows + 1, 0.0), theta;
    for (std::size_t b = 0; b < rows; ++b) pm[b + 1] = pm[b] + m[b];
    for (int k = 0; k < h.bins.count; ++k) {
        if (!(h.count[k] > 0)) continue;
        for (std::size_t b = 0; b < rows; ++b) pc[b + 1] = pc[b] + count_s(b, k);
        const double cs = pc[rows];
        if (!(cs > 0)) {
            h.error[k] = h.density[k] / std::sqrt(h.count[k]);  // counting error: nothing in s units
            continue;
        }
        const double rel = blocked_ratio_relative_error(pc.data(), pm.data(), rows, theta);
        h.error[k] = std::isfinite(rel) ? h.density[k] * rel * std::sqrt(cs / h.count[k]) : 0;
    }
}

// The ratio P(I_peak)/P(I_min) of samples in units of `unit` from fine histograms (values below
// 1e-12 units left out, as zero impulses), its errors from the base blocks in provisional units.
Ratio streamed_ratio(double i_min, double unit, std::initializer_list<const FineHistogram*> from,
                     const RatioBuilder& blocks) {
    Ratio r;
    const double lo = i_min * 2.0 / 3.0, hi = i_min * 4.0 / 3.0;
    std::vector<double> edges(RatioBuilder::kBins + 1);
    for (int k = 0; k <= RatioBuilder::kBins; ++k) edges[k] = std::max(k * RatioBuilder::kWidth, 1e-12) * unit;
    std::vector<double> peaks(RatioBuilder::kBins, 0.0);
    double n = 0, in_min = 0;
    for (const FineHistogram* h : from) {
        const std::vector<double> f = h->below(edges);
        for (int k = 0; k < RatioBuilder::kBins; ++k) peaks[k] += std::max(0.0, f[k + 1] - f[k]);
        const std::vector<double> g = h->below({1e-12 * unit, lo * unit, hi * unit});
        n += h->total() - g[0];
        in_min += g[2] - g[1];
    }
    if (!(n > 0)) return r;
    int peak = -1;
    for (int k = 0; k < RatioBuilder::kBins; ++k) {
        if ((k + 1) * RatioBuilder::kWidth <= i_min) continue;
        if (peaks[k] > 0 && (peak < 0 || peaks[k] > peaks[peak])) peak = k;
    }
    r.p_min = in_min / (n * (hi - lo));
    if (peak >= 0) {
        r.i_peak = (peak + 0.5) * RatioBuilder::kWidth;
        r.p_peak = peaks[peak] / (n * RatioBuilder::kWidth);
    }
    if (!(r.p_min > 0) || peak < 0) return r;
    r.value = r.p_peak / r.p_min;
    const Ratio s = blocks.finish();
    if (s.value > 0 && std::isfinite(s.error)) {
        r.error = s.error * r.value / s.value;
        r.error_block = s.error_block;
        r.error_plateau = s.error_plateau;
    }
    return r;
}

}  // namespace

// The base blocks as the streamed results read them: the rows filled so far (the block being
// filled counts once it holds a collision), a sum or a count of row b, and a sum's column.
struct Measurements::Blocks {
    const Measurements& m;
    std::size_t rows;
    explicit Blocks(const Measurements& of)
        : m(of),
          rows(of.block_ + (of.block_sums_[of.block_ * kDoubles + kN] > 0 || of.block_sums_[of.block_ * kDoubles + kWalls] > 0)) {
    }
    double sum(std::size_t b, std::size_t c) const { return m.block_sums_[b * kDoubles + c]; }
    double count(std::size_t b, std::size_t c) const { return static_cast<double>(m.block_counts_[b * m.count_width_ + c]); }
    std::vector<double> column(std::size_t c) const {
        std::vector<double> v(rows);
        for (std::size_t b = 0; b < rows; ++b) v[b] = sum(b, c);
        return v;
    }
};

// After the warm-up every result comes from the fine histograms and the base blocks, in the
// steps below; those of disk-disk collisions only when there were any.
void Measurements::results_streamed(MeasureResults& r) const {
    const Blocks blocks(*this);
    if (n_disk_ > 0) {
        streamed_means(r, blocks);
        double part_n[3] = {0, 0, 0};
        const double nonzero = streamed_small_impulses(r, part_n);
        streamed_histograms(r, blocks, nonzero, part_n);
        streamed_ratios(r, blocks);
        streamed_speeds(r, blocks);
    }
    if (r.mean_impulse > 0) streamed_every_collision(r);
    if (n_wall_ > 0) streamed_wall(r, blocks);
}

// <I> and <v> of disk-disk collisions, <I>'s blocked error and its halves.
void Measurements::streamed_means(MeasureResults& r, const Blocks& blocks) const {
    const double n_all = static_cast<double>(n_disk_);
    r.disk_collisions = n_disk_;
    r.mean_impulse = sum_impulse_ / n_all;
    r.mean_speed = sum_speed_ / n_all;
    std::vector<double> impulse_sums(2 * blocks.rows);
    for (std::size_t b = 0; b < blocks.rows; ++b) {
        impulse_sums[2 * b] = blocks.sum(b, kSumI);
        impulse_sums[2 * b + 1] = blocks.sum(b, kN);
    }
    const auto mean_of = [](std::span<const double> s) { return s[1] > 0 ? s[0] / s[1] : std::nan(""); };
    r.mean_impulse_error = blocked_jackknife(impulse_sums, 2, mean_of).error;
    r.mean_impulse_halves = compare_halves(impulse_sums, 2, mean_of);
}

// Zero impulses, the fractions below 1e-3 ... 1e-12 <I> and the power law between 1e-3 and 3e-2
// <I>. Fills each part's nonzero count and returns all of them.
double Measurements::streamed_small_impulses(MeasureResults& r, double part_n[3]) const {
    const double n_all = static_cast<double>(n_disk_), I = r.mean_impulse;
    // Thresholds in units of <I>: zero impulses, the small-impulse fractions, the slope range.
    const double lo = 1e-3, hi = 3e-2;
    const std::vector<double> marks{1e-12 * I, 1e-9 * I, 1e-6 * I, 1e-3 * I, 3e-2 * I};
    double below[5] = {0, 0, 0, 0, 0}, sum_log = 0;
    for (std::size_t p = 0; p < 3; ++p) {
        const std::vector<double> f = part_[p].below(marks);
        for (int k = 0; k < 5; ++k) below[k] += f[k];
        part_n[p] = static_cast<double>(n_part_[p]) - f[0];
        sum_log += part_[p].sum_log(lo * I, hi * I);
    }
    r.zero_impulses = std::llround(below[0]);
    for (int k = 0; k < 4; ++k) r.fraction_below[k] = below[3 - k] / n_all;
    const double n_in = below[4] - below[3];
    const double mean_ln = n_in > 0 ? sum_log / n_in - std::log(I) : 0;
    power_law_fit(lo, hi, n_in, mean_ln, r.small_slope, r.small_slope_error);
    return n_all - below[0];
}

// P(I): each part rebinned in units of <I>, errors blocked in units of the provisional scale.
void Measurements::streamed_histograms(MeasureResults& r, const Blocks& blocks, double nonzero,
                                       const double part_n[3]) const {
    const std::size_t rows = blocks.rows, nb = static_cast<std::size_t>(cfg_.bins.count);
    std::vector<double> nonzero_s(rows, 0.0), part_s[3];
    for (std::size_t p = 0; p < 3; ++p) {
        part_s[p] = blocks.column(kNonzero0 + p);
        for (std::size_t b = 0; b < rows; ++b) nonzero_s[b] += part_s[p][b];
    }
    const double min_samples = 2.0 * HistogramBuilder::kBaseBlocks;
    std::vector<double> all_count(nb, 0.0);
    Histogram* parts[3] = {&r.p_rare, &r.p_mixed, &r.p_frequent};
    for (std::size_t p = 0; p < 3; ++p) {
        std::vector<double> c = rebin(cfg_.bins, r.mean_impulse, {&part_[p]}, 1e-12);
        for (std::size_t k = 0; k < nb; ++k) all_count[k] += c[k];
        *parts[p] = make_histogram(cfg_.bins, std::move(c), nonzero, std::llround(part_n[p]));
        block_errors(*parts[p], rows, [&](std::size_t b, int k) { return blocks.count(b, p * nb + k); }, part_s[p],
                     min_samples);
    }
    r.p_all = make_histogram(cfg_.bins, std::move(all_count), nonzero, std::llround(nonzero));
    block_errors(
        r.p_all, rows,
        [&](std::size_t b, int k) { return blocks.count(b, k) + blocks.count(b, nb + k) + blocks.count(b, 2 * nb + k); },
        nonzero_s, min_samples);
}

// The ratios of all, rare and frequent collisions: values rebinned, errors (and the halves) from
// the blocks.
void Measurements::streamed_ratios(MeasureResults& r, const Blocks& blocks) const {
    constexpr std::size_t kw = RatioBuilder::kWidthSums;
    auto ratio_blocks = [&](std::initializer_list<std::size_t> ps) {
        std::vector<double> s(blocks.rows * kw, 0.0);
        for (std::size_t b = 0; b < blocks.rows; ++b)
            for (std::size_t p : ps) {
                s[b * kw] += blocks.sum(b, kNonzero0 + p);
                for (std::size_t c = 0; c <= static_cast<std::size_t>(RatioBuilder::kBins); ++c)
                    s[b * kw + 1 + c] += blocks.count(b, off_ratio_ + p * (RatioBuilder::kBins + 1) + c);
            }
        return RatioBuilder(cfg_.i_min, std::move(s));
    };
    const double I = r.mean_impulse;
    const RatioBuilder all_blocks = ratio_blocks({0, 1, 2});
    r.ratio = streamed_ratio(cfg_.i_min, I, {&part_[0], &part_[1], &part_[2]}, all_blocks);
    r.ratio_halves = all_blocks.halves();
    r.ratio_rare = streamed_ratio(cfg_.i_min, I, {&part_[0]}, ratio_blocks({0}));
    r.ratio_frequent = streamed_ratio(cfg_.i_min, I, {&part_[2]}, ratio_blocks({2}));
}

// Approach speeds in units of the mean speed (bins of raw speed up to 8 <v>), all and rare on
// frequent, and which of them the P(v) fit is to use.
void Measurements::streamed_speeds(MeasureResults& r, const Blocks& blocks) const {
    const double min_samples = 2.0 * HistogramBuilder::kBaseBlocks;
    const Bins vb{false, 0, 8 * r.mean_speed, static_cast<int>(kSpeedBins)};
    const double n_mixed = speed_mixed_.total();
    r.speed_all = make_histogram(vb, rebin(vb, 1.0, {&speed_all_}), static_cast<double>(n_disk_), n_disk_);
    block_errors(r.speed_all, blocks.rows, [&](std::size_t b, int k) { return blocks.count(b, off_speed_ + k); },
                 blocks.column(kN), min_samples);
    r.speed_rare_on_frequent =
        make_histogram(vb, rebin(vb, 1.0, {&speed_mixed_}), n_mixed, static_cast<std::int64_t>(n_mixed));
    block_errors(r.speed_rare_on_frequent, blocks.rows,
                 [&](std::size_t b, int k) { return blocks.count(b, off_mixed_ + k); }, blocks.column(kMixed),
                 min_samples);
    choose_speed_fit(r, static_cast<double>(n_mixed));
}

// Every collision's impulse in units of the disk-disk <I>: counting errors only.
void Measurements::streamed_every_collision(MeasureResults& r) const {
    const double n = static_cast<double>(n_disk_ + n_wall_);
    Histogram& h = r.p_every;
    h = make_histogram(cfg_.bins, rebin(cfg_.bins, r.mean_impulse, {&part_[0], &part_[1], &part_[2], &wall_}), n,
                       n_disk_ + n_wall_);
    for (std::size_t k = 0; k < static_cast<std::size_t>(cfg_.bins.count); ++k) {
        const double w = cfg_.bins.edge(static_cast<int>(k) + 1) - cfg_.bins.edge(static_cast<int>(k));
        h.error[k] = std::sqrt(h.count[k]) / (n * w);
    }
}

// The walls' (and sieve reflections') P(I) in units of their own mean, errors blocked.
void Measurements::streamed_wall(MeasureResults& r, const Blocks& blocks) const {
    r.mean_wall_impulse = sum_wall_ / static_cast<double>(n_wall_);
    r.p_wall = make_histogram(cfg_.bins, rebin(cfg_.bins, r.mean_wall_impulse, {&wall_}),
                              static_cast<double>(n_wall_), n_wall_);
    block_errors(r.p_wall, blocks.rows, [&](std::size_t b, int k) { return blocks.count(b, off_wall_ + k); },
                 blocks.column(kWalls), 2.0 * HistogramBuilder::kBaseBlocks);
}

}  // namespace impulse
