// The paper's impulse-distribution model: a disk with approach speed v hits a resting linear
// cluster of S disks, giving the impulses q^k v, k = 1..S, q = (1 + mu)/2. With cluster sizes
// P(S) = exp(-S/S_max) / (S Z_S) and a speed distribution P_v, P(I) follows without quadrature
// over v. P_v is either parametric (a Gaussian core joined C1-continuously to an exponential
// tail) or tabulated (a measured histogram of approach speeds, piecewise linear).
//   Variant A (discrete comb, each of a cluster's S collisions counted): w_S = 1;
//   variant B (discrete comb, P(I|v,S) normalised as printed in the paper): w_S = 1/S;
//   variant C (the paper's flat bar: P(I|v,S) uniform on [q^S v, q v]).
// Everything is in units where only ratios matter; P(I) is returned in i = I/<I>.
#pragma once
#include <algorithm>
#include <functional>
#include <optional>
#include <variant>
#include <vector>

namespace impulse {

// P_v: C exp(-(v-v0)^2 / 2 s^2) on [0, v*], C exp(-(v*-v0)^2 / 2 s^2) exp(-(v-v*)/lambda) above,
// lambda = s^2 / (v* - v0) (the slopes of the log match at v*). Requires v* > v0, s > 0.
// `flux`: the same times v, so P_v vanishes linearly at v = 0 as the approach speeds of
// collisions do (a pair collides at a rate proportional to its approach speed); the slopes of the
// log still match at v* with the same lambda. Then v0 may be negative; requires v* > 0 too.
struct SpeedDistribution {
    double v0 = 1.0, s = 0.4, v_star = 1.6;
    bool flux = false;
    double density(double v) const;  // normalised on [0, inf)
    double mean() const;
    double lambda() const { return s * s / (v_star - v0); }
    // Where P_v has fallen below ~e^-60 of its top (past the tail, or past the core when v*
    // lies beyond it): the range the mean and the model integrate over.
    double v_max() const { return v_star < v0 + 40 * s ? v_star + 60 * lambda() : std::max(v0, 0.0) + 40 * s; }
};

// Maximum-likelihood fit of a SpeedDistribution (of the form `flux` picks) to a histogram (bin
// centres, counts, equal widths): the multinomial log-likelihood sum count_k log P_v(v_k)
// maximised by Nelder-Mead over (v0, log s, log(v* - v0)), started from the histogram's mean
// and spread.
SpeedDistribution fit_speed_distribution(const std::vector<double>& centre,
                                         const std::vector<double>& count, bool flux = false);

// A tabulated P_v, piecewise linear between nodes v_0 = 0 < v_1 < v_2 < ... with equal steps
// above v_1 (v_j = v_1 + (j - 1) h), zero above the last node; normalised on [0, inf).
class TabulatedSpeed {
public:
    // From a histogram of approach speeds (bin centres ascending, equal widths w, counts): the
    // density count_k / (N w) at each centre, linear between centres, 0 at v = 0 (the first
    // bin's density interpolated linearly to the origin: collisions are flux-weighted, a pair's
    // collision rate grows with its approach speed, so the measured density vanishes linearly
    // there) and 0 above the first empty bin past the last occupied one (the table ends there);
    // renormalised to 1 (the interpolation moves about w P(w/2)/4 of probability). Throws
    // std::invalid_argument for fewer than two bins, unequal widths, a first centre at or
    // below 0, or no counts.
    static TabulatedSpeed from_histogram(const std::vector<double>& centre,
                                         const std::vector<double>& count);
    // A density sampled at `intervals` + 1 equal steps over [0, v_max] (e.g. a parametric
    // SpeedDistribution, to compare the table path with it), renormalised to 1.
    static TabulatedSpeed sample(const std::function<double(double)>& density, double v_max,
                                 int intervals);

    double density(double v) const;  // normalised; 0 for v < 0 and above v_max()
    double mean() const { return mean_; }
    double v_max() const { return node(p_.size() - 1); }
    std::size_t nodes() const { return p_.size(); }
    double node(std::size_t j) const { return j == 0 ? 0.0 : first_ + static_cast<double>(j - 1) * step_; }
    double node_density(std::size_t j) const { return p_[j]; }

private:
    TabulatedSpeed(double first, double step, std::vector<double> p);
    double first_ = 1, step_ = 1;  // v_1 and h
    std::vector<double> p_;        // density at the nodes
    double mean_ = 0;
};

// The P_v the model takes: parametric or tabulated.
using SpeedDensity = std::variant<SpeedDistribution, TabulatedSpeed>;
double speed_density(const SpeedDensity& p, double v);  // normalised
double speed_mean(const SpeedDensity& p);

// chi^2 of a P_v against a histogram (bin centres, counts n_k, equal widths): expected counts
// E_k = N times P_v integrated over each bin (Simpson), chi^2 = sum (n_k - E_k)^2 / n_k over the
// bins holding at least 5 counts (Neyman's form: the same bins and weights for every P_v compared
// with one histogram, so a P_v cannot drop bins by predicting too few there); dof = those bins
// - 1 - `parameters`. Counts are treated as Poisson; collisions are correlated
// in time, so the real scatter is somewhat larger (in hopper runs the batch-means errors of
// velocity.csv are 1.1 to 1.2 times Poisson) and an adequate fit sits a little above 1.
struct FitQuality {
    double chi2 = 0;
    int dof = 0;
    double per_dof() const { return dof > 0 ? chi2 / dof : 0.0; }
};
FitQuality chi2_against_histogram(const SpeedDensity& p, const std::vector<double>& centre,
                                  const std::vector<double>& count, int parameters);

enum class ModelVariant { A, B, C };

class ImpulseModel {
public:
    ImpulseModel(const SpeedDensity& pv, double restitution, double s_max, ModelVariant v);
    double mean_impulse() const { return mean_; }
    double density(double i) const;  // P(i), i = I/<I>; integrates to 1
    // P(I_peak)/P(I_min), I_peak the largest interior local maximum above i_min; nullopt when P
    // is monotone there. P(I_min) is the density at i_min (`bin` false) or its average over
    // [2/3, 4/3] i_min, the bin the simulation estimates it from (`bin` true). The two agree to
    // 0.1% up to S_max = 20; at S_max = 50 and 100 (variant B) the bin average gives 0.6% and
    // 2.2% lower ratios. The illustrative table (v0 = 1, s = 0.4, v* = 1.6) is the point value.
    std::optional<double> ratio(double i_min = 0.0075, bool bin = false) const;

private:
    double density_I(double I) const;  // P(I), I in the speed's units
    double H(double u) const;          // variant C: int_{-inf}^u P_v(e^s) ds (unnormalised)
    double pv_at(double v) const;      // P_v, unnormalised (parametric) or normalised (table)
    SpeedDensity pv_;
    double v_max_ = 0;                 // P_v is negligible (parametric) or 0 (table) above
    double q_;
    ModelVariant variant_;
    std::vector<double> p_s_;  // P(S), index S (0 unused)
    std::vector<double> w_;    // variants A, B: W_k, index k
    double norm_ = 1, mean_ = 0;
    double p_v_norm_ = 1;
    std::vector<double> h_;  // variant C: H tabulated from h_lo_ in steps of h_step_
    double h_lo_ = 0, h_step_ = 1;
};

}  // namespace impulse
