#include "observe/frequent.h"

#include <cmath>
#include <numeric>

namespace impulse {

std::vector<std::uint32_t> collisions_per_disk(std::span<const CollisionRecord> records,
                                               std::size_t disks) {
    std::vector<std::uint32_t> n(disks, 0);
    for (const auto& r : records) {
        if (r.kind == CollisionKind::SieveExit) continue;
        ++n[r.i];
        if (r.kind == CollisionKind::Disk) ++n[r.j];
    }
    return n;
}

std::vector<std::uint8_t> classify_frequent(const std::vector<std::uint32_t>& counts, double dt,
                                            double tau_bar, double factor) {
    std::vector<std::uint8_t> f(counts.size(), 0);
    if (!(dt > 0) || !(tau_bar > 0)) return f;
    const double omega0 = 1.0 / (factor * tau_bar);
    for (std::size_t i = 0; i < counts.size(); ++i) f[i] = counts[i] / dt > omega0;
    return f;
}

namespace {
// Union-find over disks; components listed in order of their smallest member.
class Components {
public:
    explicit Components(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0u); }
    std::uint32_t find(std::uint32_t x) {
        while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
        return x;
    }
    void join(std::uint32_t a, std::uint32_t b) {
        a = find(a);
        b = find(b);
        if (a != b) parent_[std::max(a, b)] = std::min(a, b);  // smaller root: deterministic
    }
    std::vector<std::vector<std::uint32_t>> groups(const std::vector<std::uint8_t>& member);

private:
    std::vector<std::uint32_t> parent_;
};

std::vector<std::vector<std::uint32_t>> Components::groups(const std::vector<std::uint8_t>& frequent) {
    const std::size_t n = frequent.size();
    std::vector<std::int64_t> index(n, -1);
    std::vector<std::vector<std::uint32_t>> clusters;
    for (std::uint32_t i = 0; i < n; ++i) {
        if (!frequent[i]) continue;
        const std::uint32_t root = find(i);
        if (index[root] < 0) {
            index[root] = static_cast<std::int64_t>(clusters.size());
            clusters.emplace_back();
        }
        clusters[static_cast<std::size_t>(index[root])].push_back(i);
    }
    return clusters;
}
}  // namespace

std::vector<std::vector<std::uint32_t>> find_clusters(std::span<const CollisionRecord> records,
                                                      const std::vector<std::uint8_t>& frequent) {
    Components c(frequent.size());
    for (const auto& r : records)
        if (r.kind == CollisionKind::Disk && frequent[r.i] && frequent[r.j]) c.join(r.i, r.j);
    return c.groups(frequent);
}

std::vector<std::vector<std::uint32_t>> find_clusters_by_contact(
    const std::vector<Vec2>& positions, const std::vector<std::uint8_t>& frequent, double distance) {
    std::vector<std::uint32_t> f;
    for (std::uint32_t i = 0; i < frequent.size(); ++i)
        if (frequent[i]) f.push_back(i);
    Components c(frequent.size());
    const double d2 = distance * distance;  // O(F^2) over frequent disks only (~5% of N)
    for (std::size_t a = 0; a < f.size(); ++a)
        for (std::size_t b = a + 1; b < f.size(); ++b)
            if ((positions[f[a]] - positions[f[b]]).squaredNorm() < d2) c.join(f[a], f[b]);
    return c.groups(frequent);
}

double cluster_aspect(const std::vector<Vec2>& p) {
    if (p.size() < 2) return 1.0;
    Vec2 m(0, 0);
    for (const auto& x : p) m += x;
    m /= static_cast<double>(p.size());
    double xx = 0, yy = 0, xy = 0;
    for (const auto& x : p) {
        const Vec2 d = x - m;
        xx += d.x() * d.x();
        yy += d.y() * d.y();
        xy += d.x() * d.y();
    }
    const double tr = xx + yy, det = xx * yy - xy * xy;
    const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
    const double l1 = tr / 2 + disc, l2 = std::max(0.0, tr / 2 - disc);
    return l1 > 0 ? std::sqrt(l2 / l1) : 1.0;
}

double mean_cluster_size(double s_max) {
    const double q = std::exp(-1.0 / s_max);
    const double z = -std::log1p(-q);
    return q / ((1 - q) * z);
}

double smax_from_mean(double mean_s) {
    if (!(mean_s > 1)) return 0;
    // <S>(S_max) rises monotonically from 1 (S_max -> 0) without bound: bisect in log S_max.
    double lo = 1e-3, hi = 1e9;
    for (int k = 0; k < 200; ++k) {
        const double mid = std::sqrt(lo * hi);
        (mean_cluster_size(mid) < mean_s ? lo : hi) = mid;
    }
    return std::sqrt(lo * hi);
}

}  // namespace impulse
