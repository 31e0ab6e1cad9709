// Frequent colliders and their clusters (the paper; docs/physics.md §5).
//
// tau_bar is the mean time between collisions (disk-disk plus wall) of the whole system over the
// measured run so far, and omega0 = 1 / (factor * tau_bar). Over each window of K collisions,
// lasting dt, a disk is *frequent* if its own collision rate n_i / dt exceeds omega0, i.e. if
// n_i > dt / (factor * tau_bar). For a window as long as the average (dt = K tau_bar) that is
// n_i > K / factor: 20 collisions in 1000 events by default, against a mean of 2K/N = 4. (The
// paper's wording, "a minimum number of collisions a frequently colliding particle must undergo
// in a given number of events", is this count.)
//
// A disk-disk collision is attributed by its partners: both frequent, both rare, or mixed. The
// paper's "frequent" and "rare" distributions are the first two; the other reading (a collision
// is frequent if either partner is) is frequent + mixed, also reported.
//
// Clusters are the connected components of frequent disks linked by a collision between two
// frequent disks in the window.
#pragma once
#include <cstdint>
#include <span>
#include <vector>

#include "observe/observer.h"
#include "vec.h"

namespace impulse {

enum class Attribution : std::uint8_t { Rare = 0, Mixed = 1, Frequent = 2 };

// Per-disk collision counts in a window (disk-disk counts both partners; walls and sieve count
// the disk).
std::vector<std::uint32_t> collisions_per_disk(std::span<const CollisionRecord> records,
                                               std::size_t disks);

// Frequent flags for one window.
std::vector<std::uint8_t> classify_frequent(const std::vector<std::uint32_t>& counts, double dt,
                                            double tau_bar, double factor);

// Inline: called once per collision by the impulse record.
inline Attribution attribute(const CollisionRecord& r, const std::vector<std::uint8_t>& frequent) {
    const bool a = frequent[r.i];
    const bool b = r.kind == CollisionKind::Disk ? frequent[r.j] != 0 : a;
    if (a && b) return Attribution::Frequent;
    if (a || b) return Attribution::Mixed;
    return Attribution::Rare;
}

// Connected components of frequent disks; each cluster lists its disks.
std::vector<std::vector<std::uint32_t>> find_clusters(std::span<const CollisionRecord> records,
                                                      const std::vector<std::uint8_t>& frequent);

// The contact-distance variant: frequent disks whose centres are closer than `distance`
// (positions indexed by disk; only frequent disks are looked at).
std::vector<std::vector<std::uint32_t>> find_clusters_by_contact(
    const std::vector<Vec2>& positions, const std::vector<std::uint8_t>& frequent, double distance);

// sqrt(lambda_min / lambda_max) of the gyration tensor: 0 for disks on a line, 1 for isotropic.
double cluster_aspect(const std::vector<Vec2>& positions);

// Maximum-likelihood S_max for P(S) = exp(-S/S_max) / (S Z), S >= 1, from the sample mean of S:
// the exponential family's likelihood equation is <S>_model(S_max) = <S>_sample. Returns 0 when
// mean_s <= 1 (every cluster a singleton: S_max -> 0).
double smax_from_mean(double mean_s);
// The model's mean cluster size for a given S_max.
double mean_cluster_size(double s_max);

}  // namespace impulse
