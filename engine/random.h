// Deterministic random numbers: xoshiro256** seeded through splitmix64, with our own conversions
// to uniform and normal variates. std::uniform_real_distribution and std::normal_distribution are
// not specified bit-for-bit by the standard, so using them would tie results to one libstdc++.
#pragma once
#include <cmath>
#include <cstdint>

namespace impulse {

class Random {
public:
    explicit Random(std::uint64_t seed) {
        std::uint64_t x = seed;
        for (auto& w : s_) w = splitmix64(x);
    }

    std::uint64_t next_u64() {
        const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
        const std::uint64_t t = s_[1] << 17;
        s_[2] ^= s_[0];
        s_[3] ^= s_[1];
        s_[1] ^= s_[2];
        s_[0] ^= s_[3];
        s_[2] ^= t;
        s_[3] = rotl(s_[3], 45);
        return result;
    }

    // Uniform in [0, 1), 53 random bits.
    double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }

    // Standard normal by the Box-Muller transform (one value per call; the partner is dropped to
    // keep the stream position a simple function of the number of calls).
    double normal() {
        const double u1 = 1.0 - uniform();  // (0, 1]: log is finite
        const double u2 = uniform();
        return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
    }

    // Checkpoints.
    void get_state(std::uint64_t out[4]) const {
        for (int k = 0; k < 4; ++k) out[k] = s_[k];
    }
    void set_state(const std::uint64_t in[4]) {
        for (int k = 0; k < 4; ++k) s_[k] = in[k];
    }

private:
    static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
    static std::uint64_t splitmix64(std::uint64_t& x) {
        std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
        return z ^ (z >> 31);
    }
    std::uint64_t s_[4];
};

}  // namespace impulse
