// The paper's impulse-distribution model (PHYSICS.md §5): a disk with approach speed v hits a
// resting linear cluster of S disks, giving the impulses q^k v, k = 1..S, q = (1 + mu)/2. With
// cluster sizes P(S) = exp(-S/S_max) / (S Z_S) and a speed distribution P_v (a Gaussian core
// joined C1-continuously to an exponential tail), P(I) follows without quadrature over v.
//   Variant A (discrete comb, each of a cluster's S collisions counted): w_S = 1;
//   variant B (discrete comb, P(I|v,S) normalised as printed in the paper): w_S = 1/S;
//   variant C (the paper's flat bar: P(I|v,S) uniform on [q^S v, q v]).
// Everything is in units where only ratios matter; P(I) is returned in i = I/<I>.
#pragma once
#include <optional>
#include <vector>

namespace impulse {

// P_v: C exp(-(v-v0)^2 / 2 s^2) on [0, v*], C exp(-(v*-v0)^2 / 2 s^2) exp(-(v-v*)/lambda) above,
// lambda = s^2 / (v* - v0) (the slopes of the log match at v*). Requires v* > v0, s > 0.
struct SpeedDistribution {
    double v0 = 1.0, s = 0.4, v_star = 1.6;
    double density(double v) const;  // normalised on [0, inf)
    double mean() const;
    double lambda() const { return s * s / (v_star - v0); }
};

// Maximum-likelihood fit of a SpeedDistribution to a histogram (bin centres, counts, equal
// widths): the multinomial log-likelihood sum count_k log P_v(v_k) maximised by Nelder-Mead over
// (v0, log s, log(v* - v0)), started from the histogram's mean and spread.
SpeedDistribution fit_speed_distribution(const std::vector<double>& centre,
                                         const std::vector<double>& count);

enum class ModelVariant { A, B, C };

class ImpulseModel {
public:
    ImpulseModel(const SpeedDistribution& pv, double restitution, double s_max, ModelVariant v);
    double mean_impulse() const { return mean_; }
    double density(double i) const;  // P(i), i = I/<I>; integrates to 1
    // P(I_peak)/P(I_min), I_peak the largest interior local maximum above i_min; nullopt when P
    // is monotone there. P(I_min) is the density at i_min (`bin` false) or its average over
    // [2/3, 4/3] i_min, the bin the simulation estimates it from (`bin` true). The two agree to
    // 0.1% up to S_max = 20; at S_max = 50 and 100 (variant B) the bin average gives 0.6% and
    // 2.2% lower ratios. PHYSICS.md §5's illustrative table is the point value.
    std::optional<double> ratio(double i_min = 0.0075, bool bin = false) const;

private:
    double density_I(double I) const;  // P(I), I in the speed's units
    double H(double u) const;          // variant C: int_{-inf}^u P_v(e^s) ds (unnormalised)
    SpeedDistribution pv_;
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
