#include "observe/measurements.h"

#include <algorithm>
#include <cmath>

#include "engine.h"
#include "model.h"

namespace impulse {

Measurements::Measurements(const MeasureConfig& c, std::size_t disks)
    : cfg_(c), disks_(disks), frequent_(disks, 0), cluster_count_(2, 0) {
    // Growing the sample vector while the run goes is what made this observer cost 27% of the
    // loop's speed (measured, bench effects); reserving brings it to ~8%. Capped at 1e7 samples
    // (120 MB): longer runs grow from there.
    if (cfg_.impulses && cfg_.expected_collisions > 0)
        disk_.reserve(static_cast<std::size_t>(std::min<std::int64_t>(cfg_.expected_collisions, 10000000)));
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
            if (r.kind == CollisionKind::Disk) {
                disk_.push_back({static_cast<float>(r.impulse), static_cast<float>(r.normal_speed),
                                 attribute(r, frequent_)});
            } else if (r.kind == CollisionKind::Wall || r.kind == CollisionKind::SieveReflect) {
                wall_impulse_.push_back(r.impulse);
            }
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
            window_mean_s_.push_back(sum / static_cast<double>(clusters.size()));
            window_s_weight_.push_back(static_cast<double>(clusters.size()));
        }
    }
}

MeasureResults Measurements::results() const {
    MeasureResults r;
    r.tau_bar = collisions_ > 0 ? time_ / static_cast<double>(collisions_) : 0;
    r.frequent_fraction = windows_ > 0 ? frequent_sum_ / static_cast<double>(windows_) : 0;

    if (cfg_.impulses && !disk_.empty()) {
        // Pass 1: means and the size of each part (for batch assignment); pass 2 streams every
        // sample into its histograms and ratios, copying nothing.
        double sum = 0, vs = 0;
        std::int64_t part_n[3] = {0, 0, 0};
        // <I> and its blocked error from base blocks of the samples in time order (sum I, count).
        constexpr std::size_t kBlocks = HistogramBuilder::kBaseBlocks;
        std::vector<double> impulse_sums(2 * kBlocks, 0);
        for (std::size_t k = 0; k < disk_.size(); ++k) {
            const auto& d = disk_[k];
            sum += d.impulse;
            vs += d.speed;
            const std::size_t b = k * kBlocks / disk_.size();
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
        {
            // Small impulses: the threshold fractions, and the exponent a of P(i) ~ i^a on
            // [lo, hi] by maximum likelihood on the raw samples (a fit to binned log densities
            // is biased where bins are sparse: empty ones must be dropped). For a power law on
            // [lo, hi], E_a[ln i] = d ln Z / da with Z = (hi^u - lo^u) / u, u = a + 1: the
            // likelihood equation is E_a[ln i] = mean ln i, E_a rising in a; its error is
            // 1 / sqrt(n Var_a[ln i]).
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
            auto mean_log = [&](double a) {
                const double u = a + 1, la = std::log(lo), lb = std::log(hi);
                if (std::fabs(u) < 1e-9) return 0.5 * (la + lb);
                const double pa = std::pow(lo, u), pb = std::pow(hi, u);
                return (pb * (u * lb - 1) - pa * (u * la - 1)) / (u * (pb - pa));
            };
            if (n_in >= 10) {
                const double target = sum_log / static_cast<double>(n_in);
                double a0 = -0.999, a1 = 10;
                if (mean_log(a0) < target && mean_log(a1) > target) {
                    for (int it = 0; it < 200; ++it) {
                        const double m = 0.5 * (a0 + a1);
                        (mean_log(m) < target ? a0 : a1) = m;
                    }
                    r.small_slope = 0.5 * (a0 + a1);
                    const double h = 1e-4;
                    const double var = (mean_log(r.small_slope + h) - mean_log(r.small_slope - h)) / (2 * h);
                    r.small_slope_error = var > 0 ? 1 / std::sqrt(static_cast<double>(n_in) * var) : 0;
                }
            }
        }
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
        r.fit_on_rare_on_frequent = n_mixed >= 1000;
        const Histogram& h = r.fit_on_rare_on_frequent ? r.speed_rare_on_frequent : r.speed_all;
        const SpeedDistribution fit = fit_speed_distribution(h.centre, h.count);
        r.fit_v0 = fit.v0;
        r.fit_s = fit.s;
        r.fit_v_star = fit.v_star;
    }
    if (cfg_.impulses && r.mean_impulse > 0) {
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
    if (cfg_.impulses && !wall_impulse_.empty()) {
        double sum = 0;
        for (double I : wall_impulse_) sum += I;
        r.mean_wall_impulse = sum / static_cast<double>(wall_impulse_.size());
        std::vector<double> i;
        i.reserve(wall_impulse_.size());
        for (double I : wall_impulse_) i.push_back(I / r.mean_wall_impulse);
        r.p_wall = histogram(i, cfg_.bins, static_cast<double>(i.size()));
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
        // Error of S_max: blocked jackknife over windows of (sum S, clusters), the estimator
        // applied to each replica's <S>.
        std::vector<double> sums;
        sums.reserve(2 * window_mean_s_.size());
        for (std::size_t k = 0; k < window_mean_s_.size(); ++k) {
            sums.push_back(window_mean_s_[k] * window_s_weight_[k]);
            sums.push_back(window_s_weight_[k]);
        }
        const auto smax_of = [](std::span<const double> x) { return x[1] > 0 ? smax_from_mean(x[0] / x[1]) : std::nan(""); };
        const BlockedEstimate e = blocked_jackknife(sums, 2, smax_of);
        r.s_max_error = e.error;
        r.s_max_error_plateau = e.plateau;
        r.s_max_halves = compare_halves(sums, 2, smax_of);
    }
    return r;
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
    out.section("measurements.v1");
    out.pod(static_cast<std::uint64_t>(disks_));
    out.pod(time_);
    out.pod(collisions_);
    out.pod(windows_);
    out.pod(frequent_sum_);
    out.vec(frequent_);
    out.vec(disk_);
    out.vec(wall_impulse_);
    out.vec(cluster_count_);
    out.vec(window_mean_s_);
    out.vec(window_s_weight_);
    out.pod(aspect_sum_);
    out.pod(aspect_n_);
}

void Measurements::load(CheckpointReader& in) {
    in.section("measurements.v1");
    std::uint64_t n = 0;
    in.pod(n);
    if (n != disks_) throw CheckpointError("checkpoint: measurements for another number of disks");
    in.pod(time_);
    in.pod(collisions_);
    in.pod(windows_);
    in.pod(frequent_sum_);
    in.vec(frequent_);
    in.vec(disk_);
    in.vec(wall_impulse_);
    in.vec(cluster_count_);
    in.vec(window_mean_s_);
    in.vec(window_s_weight_);
    in.pod(aspect_sum_);
    in.pod(aspect_n_);
}

}  // namespace impulse
