#include "analysis/model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace impulse {

namespace {
double core(const SpeedDistribution& p, double v) {
    const double x = (v - p.v0) / p.s;
    return std::exp(-0.5 * x * x);
}
// Unnormalised P_v.
double raw(const SpeedDistribution& p, double v) {
    if (v < 0) return 0;
    const double f = v <= p.v_star ? core(p, v) : core(p, p.v_star) * std::exp(-(v - p.v_star) / p.lambda());
    return p.flux ? v * f : f;
}
double raw_integral(const SpeedDistribution& p) {
    // int_0^v* exp(-(v-v0)^2/2s^2) dv, and for `flux` int_0^v* v exp(...) dv = s^2 (e(0) - e(v*))
    // + v0 times the former; the tail C int_v*^inf v^m exp(-(v-v*)/lambda) dv.
    const double g = p.s * std::sqrt(M_PI / 2) *
                     (std::erf((p.v_star - p.v0) / (p.s * M_SQRT2)) - std::erf(-p.v0 / (p.s * M_SQRT2)));
    const double l = p.lambda();
    if (!p.flux) return g + core(p, p.v_star) * l;
    return p.s * p.s * (core(p, 0) - core(p, p.v_star)) + p.v0 * g + core(p, p.v_star) * l * (p.v_star + l);
}
}  // namespace

double SpeedDistribution::density(double v) const { return raw(*this, v) / raw_integral(*this); }

double SpeedDistribution::mean() const {
    // Numerically (Simpson on [0, v_max]); smooth integrand.
    const double hi = v_max();
    const int n = 20000;
    const double h = hi / n;
    double sum = 0;
    for (int k = 0; k <= n; ++k) {
        const double v = k * h;
        const double w = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
        sum += w * v * raw(*this, v);
    }
    return sum * h / 3 / raw_integral(*this);
}

TabulatedSpeed::TabulatedSpeed(double first, double step, std::vector<double> p)
    : first_(first), step_(step), p_(std::move(p)) {
    // Exact integrals of the piecewise linear density and of v times it.
    double area = 0, moment = 0;
    for (std::size_t j = 0; j + 1 < p_.size(); ++j) {
        const double a = node(j), b = node(j + 1);
        area += 0.5 * (b - a) * (p_[j] + p_[j + 1]);
        moment += (b - a) / 6 * (p_[j] * (2 * a + b) + p_[j + 1] * (a + 2 * b));
    }
    if (!(area > 0) || !std::isfinite(area))
        throw std::invalid_argument("tabulated speed distribution: no positive density");
    for (double& x : p_) x /= area;
    mean_ = moment / area;
}

TabulatedSpeed TabulatedSpeed::from_histogram(const std::vector<double>& centre,
                                              const std::vector<double>& count) {
    const std::size_t n = centre.size();
    if (n < 2 || count.size() != n)
        throw std::invalid_argument("speed histogram: needs at least two bins, one count each");
    const double w = (centre.back() - centre.front()) / static_cast<double>(n - 1);
    if (!(w > 0) || !(centre.front() > 0))
        throw std::invalid_argument("speed histogram: bin centres must ascend from above 0");
    for (std::size_t k = 1; k < n; ++k)
        if (std::fabs(centre[k] - centre[k - 1] - w) > 1e-6 * w)
            throw std::invalid_argument("speed histogram: bins of unequal width");
    double total = 0;
    for (double c : count) {
        if (!(c >= 0)) throw std::invalid_argument("speed histogram: a negative or non-numeric count");
        total += c;
    }
    if (!(total > 0)) throw std::invalid_argument("speed histogram: no counts");
    // Nodes 0 and the centres, up to the first empty bin above the last occupied one.
    std::size_t last = n - 1;
    while (last > 0 && count[last - 1] == 0) --last;
    std::vector<double> p;
    p.reserve(last + 2);
    p.push_back(0);
    for (std::size_t k = 0; k <= last; ++k) p.push_back(count[k] / (total * w));
    return TabulatedSpeed(centre.front(), w, std::move(p));
}

TabulatedSpeed TabulatedSpeed::sample(const std::function<double(double)>& density, double v_max,
                                      int intervals) {
    if (!(v_max > 0) || intervals < 1)
        throw std::invalid_argument("tabulated speed distribution: needs v_max > 0 and intervals >= 1");
    const double h = v_max / intervals;
    std::vector<double> p(static_cast<std::size_t>(intervals) + 1);
    for (int j = 0; j <= intervals; ++j) p[static_cast<std::size_t>(j)] = std::max(0.0, density(j * h));
    return TabulatedSpeed(h, h, std::move(p));
}

double TabulatedSpeed::density(double v) const {
    const std::size_t m = p_.size();
    if (v < 0 || v > v_max()) return 0;
    std::size_t j = 0;  // the segment [node(j), node(j + 1)] holding v
    if (v >= first_) j = std::min(m - 2, static_cast<std::size_t>((v - first_) / step_) + 1);
    const double a = node(j), b = node(j + 1);
    const double f = std::clamp((v - a) / (b - a), 0.0, 1.0);
    return p_[j] * (1 - f) + p_[j + 1] * f;
}

double speed_density(const SpeedDensity& p, double v) {
    if (const auto* t = std::get_if<TabulatedSpeed>(&p)) return t->density(v);
    return std::get<SpeedDistribution>(p).density(v);
}

double speed_mean(const SpeedDensity& p) {
    if (const auto* t = std::get_if<TabulatedSpeed>(&p)) return t->mean();
    return std::get<SpeedDistribution>(p).mean();
}

FitQuality chi2_against_histogram(const SpeedDensity& p, const std::vector<double>& centre,
                                  const std::vector<double>& count, int parameters) {
    FitQuality q;
    const std::size_t n = std::min(centre.size(), count.size());
    if (n < 2) return q;
    const double w = (centre[n - 1] - centre[0]) / static_cast<double>(n - 1);
    double total = 0;
    for (std::size_t k = 0; k < n; ++k) total += count[k];
    int bins = 0;
    for (std::size_t k = 0; k < n; ++k) {
        if (!(count[k] >= 5)) continue;
        // Simpson on 8 intervals of the bin.
        const double lo = centre[k] - 0.5 * w;
        double integral = 0;
        for (int m = 0; m <= 8; ++m) {
            const double c = (m == 0 || m == 8) ? 1 : (m % 2 ? 4 : 2);
            integral += c * speed_density(p, lo + w * m / 8);
        }
        const double d = count[k] - total * integral * w / 24;
        q.chi2 += d * d / count[k];
        ++bins;
    }
    q.dof = bins - 1 - parameters;
    return q;
}

SpeedDistribution fit_speed_distribution(const std::vector<double>& centre,
                                         const std::vector<double>& count, bool flux) {
    double n = 0, m1 = 0, m2 = 0;
    for (std::size_t k = 0; k < centre.size(); ++k) {
        n += count[k];
        m1 += count[k] * centre[k];
        m2 += count[k] * centre[k] * centre[k];
    }
    if (!(n > 0)) return SpeedDistribution{1.0, 0.4, 1.6, flux};
    m1 /= n;
    const double sd = std::sqrt(std::max(1e-12, m2 / n - m1 * m1));
    auto make = [flux](const std::array<double, 3>& x) {
        return SpeedDistribution{x[0], std::exp(x[1]), x[0] + std::exp(x[2]), flux};
    };
    auto nll = [&](const std::array<double, 3>& x) {
        const SpeedDistribution p = make(x);
        if (flux && !(p.v_star > 0)) return 1e300;
        double l = 0;
        for (std::size_t k = 0; k < centre.size(); ++k)
            if (count[k] > 0) l -= count[k] * std::log(std::max(p.density(centre[k]), 1e-300));
        return std::isfinite(l) ? l : 1e300;
    };
    // Nelder-Mead with the standard coefficients.
    std::array<std::array<double, 3>, 4> x;
    x[0] = {m1, std::log(sd), std::log(sd)};
    for (int k = 1; k < 4; ++k) {
        x[k] = x[0];
        x[k][k - 1] += 0.3;
    }
    std::array<double, 4> f;
    for (int k = 0; k < 4; ++k) f[k] = nll(x[k]);
    for (int iter = 0; iter < 2000; ++iter) {
        std::array<int, 4> o{0, 1, 2, 3};
        std::sort(o.begin(), o.end(), [&](int a, int b) { return f[a] < f[b]; });
        if (std::fabs(f[o[3]] - f[o[0]]) < 1e-10 * (1 + std::fabs(f[o[0]]))) break;
        std::array<double, 3> c{0, 0, 0};
        for (int k = 0; k < 3; ++k)
            for (int d = 0; d < 3; ++d) c[d] += x[o[k]][d] / 3;
        auto along = [&](double t) {
            std::array<double, 3> y;
            for (int d = 0; d < 3; ++d) y[d] = c[d] + t * (x[o[3]][d] - c[d]);
            return y;
        };
        const auto xr = along(-1);
        const double fr = nll(xr);
        if (fr < f[o[0]]) {
            const auto xe = along(-2);
            const double fe = nll(xe);
            if (fe < fr) { x[o[3]] = xe; f[o[3]] = fe; }
            else { x[o[3]] = xr; f[o[3]] = fr; }
        } else if (fr < f[o[2]]) {
            x[o[3]] = xr;
            f[o[3]] = fr;
        } else {
            const auto xc = along(0.5);
            const double fc = nll(xc);
            if (fc < f[o[3]]) {
                x[o[3]] = xc;
                f[o[3]] = fc;
            } else {
                for (int k = 1; k < 4; ++k) {
                    for (int d = 0; d < 3; ++d) x[o[k]][d] = x[o[0]][d] + 0.5 * (x[o[k]][d] - x[o[0]][d]);
                    f[o[k]] = nll(x[o[k]]);
                }
            }
        }
    }
    int best = 0;
    for (int k = 1; k < 4; ++k)
        if (f[k] < f[best]) best = k;
    return make(x[best]);
}

ImpulseModel::ImpulseModel(const SpeedDensity& pv, double restitution, double s_max,
                           ModelVariant variant)
    : pv_(pv), q_(0.5 * (1 + restitution)), variant_(variant) {
    if (const auto* p = std::get_if<SpeedDistribution>(&pv_)) {
        p_v_norm_ = raw_integral(*p);
        v_max_ = p->v_max();
    } else {
        p_v_norm_ = 1;  // the table is normalised
        v_max_ = std::get<TabulatedSpeed>(pv_).v_max();
    }
    // P(S) up to where exp(-S/S_max) < 1e-17.
    const int s_cap = std::max(2, static_cast<int>(std::ceil(40 * s_max)));
    const double z = -std::log1p(-std::exp(-1.0 / s_max));
    p_s_.assign(s_cap + 1, 0);
    for (int S = 1; S <= s_cap; ++S) p_s_[S] = std::exp(-S / s_max) / (S * z);
    const double vmean = speed_mean(pv_);
    if (variant_ == ModelVariant::C) {
        // Flat bar: each cluster hit contributes a normalised P(I|v,S) (a spike at q v for S = 1),
        // so <I> = <v> sum_S P(S) <I/v>_S, with the bar's mean (q + q^S)/2 for S >= 2.
        double m = 0, n = 0;
        for (int S = 1; S <= s_cap; ++S) {
            m += p_s_[S] * (S == 1 ? q_ : 0.5 * (q_ + std::pow(q_, S)));
            n += p_s_[S];
        }
        norm_ = n;
        mean_ = vmean * m / n;
        // H on a uniform grid in u = ln v, trapezoid rule (P_v as pv_at() gives it).
        const int points = 100000;
        h_lo_ = std::log(1e-9);
        const double h_hi = std::log(v_max_);
        h_step_ = (h_hi - h_lo_) / (points - 1);
        h_.assign(points, 0);
        double prev = pv_at(std::exp(h_lo_));
        for (int k = 1; k < points; ++k) {
            const double cur = pv_at(std::exp(h_lo_ + k * h_step_));
            h_[k] = h_[k - 1] + 0.5 * (prev + cur) * h_step_;
            prev = cur;
        }
        return;
    }
    // W_k = sum_{S >= k} w_S P(S).
    w_.assign(s_cap + 2, 0);
    for (int k = s_cap; k >= 1; --k)
        w_[k] = w_[k + 1] + (variant_ == ModelVariant::A ? 1.0 : 1.0 / k) * p_s_[k];
    double nw = 0, m = 0;
    for (int k = 1; k <= s_cap; ++k) {
        nw += w_[k];
        m += w_[k] * std::pow(q_, k);
    }
    norm_ = nw;
    mean_ = vmean * m / nw;
}

double ImpulseModel::pv_at(double v) const {
    if (const auto* t = std::get_if<TabulatedSpeed>(&pv_)) return t->density(v);
    return raw(*std::get_if<SpeedDistribution>(&pv_), v);
}

double ImpulseModel::density_I(double I) const {
    if (!(I > 0)) return 0;
    const double v_max = v_max_;
    double sum = 0;
    if (variant_ != ModelVariant::C) {
        // Comb: sum_k W_k q^-k P_v(I q^-k), stopping once I q^-k is past the tail.
        double qk = 1;
        for (std::size_t k = 1; k < w_.size(); ++k) {
            qk *= q_;
            const double v = I / qk;
            if (v > v_max) break;
            sum += w_[k] / qk * pv_at(v);
        }
        return sum / (norm_ * p_v_norm_);
    }
    // Flat bar: S = 1 is the spike q v, P(I) = P_v(I/q)/q. For S >= 2 the bar density
    // 1/(v (q - q^S)) on v in [I/q, I/q^S] integrates to H(ln(I/q^S)) - H(ln(I/q)), with
    // H(u) = int_{-inf}^u P_v(e^s) ds tabulated in ln v.
    sum += p_s_[1] * pv_at(I / q_) / q_;
    const double a = H(std::log(I / q_));
    double qs = q_;
    for (std::size_t S = 2; S < p_s_.size(); ++S) {
        qs *= q_;
        sum += p_s_[S] * (H(std::log(I / qs)) - a) / (q_ - qs);
    }
    return sum / (norm_ * p_v_norm_);
}

double ImpulseModel::H(double u) const {
    if (u <= h_lo_) return 0;
    const double x = (u - h_lo_) / h_step_;
    const std::size_t k = static_cast<std::size_t>(x);
    if (k + 1 >= h_.size()) return h_.back();
    const double f = x - static_cast<double>(k);
    return h_[k] * (1 - f) + h_[k + 1] * f;
}

double ImpulseModel::density(double i) const { return mean_ * density_I(i * mean_); }

std::optional<double> ImpulseModel::ratio(double i_min, bool bin) const {
    double p_min = density(i_min);
    if (bin) {  // the average density over [2/3, 4/3] i_min, as the simulation's bin
        const double lo = i_min * 2 / 3, hi = i_min * 4 / 3;
        const int n = 200;
        p_min = 0;
        for (int k = 0; k <= n; ++k) {
            const double w = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
            p_min += w * density(lo + (hi - lo) * k / n);
        }
        p_min /= 3.0 * n;
    }
    // Interior local maxima on a fine grid above i_min.
    const int m = 6000;
    const double top = 6.0;
    std::optional<double> best;
    double prev2 = density(i_min), prev = density(i_min + (top - i_min) / m);
    for (int k = 2; k <= m; ++k) {
        const double cur = density(i_min + (top - i_min) * k / m);
        if (prev > prev2 && prev >= cur && (!best || prev > *best)) best = prev;
        prev2 = prev;
        prev = cur;
    }
    if (!best || !(p_min > 0)) return std::nullopt;
    return *best / p_min;
}

}  // namespace impulse
