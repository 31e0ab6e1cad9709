// The event-driven engine. Built once from a validated SceneDef; `run` advances it by a number of
// collisions. The loop itself lives in engine_loop.h and is a template over the scene's effects
// (gravity, periodic box or walls, regularisation, observers), so an effect a scene does not ask
// for is not in its loop at all. engine.cpp picks the instantiation once per run.
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cells.h"
#include "checkpoint.h"
#include "hopper.h"
#include "observe/observer.h"
#include "particles.h"
#include "random.h"
#include "scene.h"
#include "schedule.h"
#include "snapshot.h"

namespace impulse {

// Events by kind. "Collisions" (disk, wall, sieve) are what every figure calls events; the rest are
// the engine's own bookkeeping and are counted apart.
struct EventCounts {
    std::int64_t disk = 0, wall = 0, sieve_reflect = 0, sieve_exit = 0;  // collisions
    std::int64_t cell = 0;          // virtual: cell crossings
    std::int64_t stale = 0;         // virtual: popped events invalidated by a partner's collision
    std::int64_t graze = 0;         // virtual: re-validation found the pair no longer approaching
    std::int64_t injection = 0;     // virtual: disks re-injected
    std::int64_t inject_retry = 0;  // virtual: no room at the top; tried again later
    std::int64_t regularised = 0;   // collisions made (more) elastic by the collapse remedy
    std::int64_t collisions() const { return disk + wall + sieve_reflect + sieve_exit; }
};

struct EngineParams {
    double sigma = 1, sigma2 = 1, radius = 0.5, mass = 1;
    double restitution = 0.9;
    double sieve_reflect = 0.4;
    double tc = 1e-4, v_cutoff = 1e-4;
    Vec2 gravity{0, -1};
    Regularise regularise = Regularise::TC;  // as run (None when nothing dissipates)
    InjectVelocity inject_velocity = InjectVelocity::Exit;
    std::int64_t window = 1000;
    // Stall (inelastic collapse, Zeno): `stall_block` consecutive collisions spanning less than
    // `stall_span` of simulated time. The span is 1e-10 of the time a disk needs to move one
    // diameter at the scene's speed scale (max of sqrt(g d) and the initial rms speed): a real
    // flow, even a TC-regularised one micro-bouncing at 1/tc per disk, is many orders of
    // magnitude slower than that, while a Zeno sequence whose intervals have shrunk to the
    // rounding of the clock is caught within one block.
    std::int64_t stall_block = 1000;
    double stall_span = 1e-10;
    // ... or this many consecutive events of any kind without the clock moving at all.
    std::int64_t stall_events = 1000000;
    // ... or this many consecutive events with no collision among them: the disks no longer
    // meet (in a periodic box, groups moving in parallel lanes), and only cell crossings are
    // left, for ever. A gas dilute enough to need this many crossings per collision would have
    // a packing fraction near 1e-6.
    std::int64_t idle_events = 10000000;
    double rebase_after = 1024;  // shift all clocks back once engine time passes this
};

class Engine {
public:
    // Builds the world of a validated scene (throws ValidationFailure if the disks do not fit).
    explicit Engine(const SceneDef& scene);
    // A world of hand-placed disks in a given geometry (tests, validation scenes).
    Engine(const SceneDef& scene, Geometry geometry, const std::vector<Vec2>& positions,
           const std::vector<Vec2>& velocities);

    // Advances by `collisions` collisions, reporting windows to `observers` (may be empty).
    // Throws StallError when the clock stops advancing, InvariantError on a broken invariant.
    void run(std::int64_t collisions, const std::vector<Observer*>& observers = {});

    // State.
    std::size_t size() const { return disk_.size(); }
    double time() const { return t_offset_ + now_; }  // simulated time since the start
    Vec2 position(std::size_t i) const;  // at the current time
    Vec2 velocity(std::size_t i) const;
    bool parked(std::size_t i) const { return disk_[i].cell < 0; }
    const Geometry& geometry() const { return geometry_; }
    const EngineParams& params() const { return p_; }
    const EventCounts& counts() const { return counts_; }
    double max_overlap() const { return max_overlap_; }  // worst seen at a collision, in d

    double kinetic_energy() const;
    double potential_energy() const;  // -m g.r summed (hopper energy balance)
    Vec2 momentum() const;
    // Granular temperature T = sum m |v - <v>|^2 / 2 / (N - 1): KE/(N-1) for zero total momentum.
    double temperature() const;
    // Full O(N) check over neighbours: largest overlap of any pair or disk and wall now (>= 0).
    double measure_overlap() const;
    // Every disk that is not parked lies inside the domain (within tol of the walls)?
    bool all_inside(double tol = 1e-9) const;
    // FNV-1a over the bytes of every disk's position and velocity at the current time.
    std::uint64_t state_hash() const;
    Snapshot snapshot(std::int64_t event) const;
    std::vector<std::string> effects() const { return effects_; }

    // Live steering (`impulse live`), between run()s: sets one parameter of the running system —
    // hopper.opening (the ceiling stays where it is: the straight section grows or shrinks),
    // hopper.sieve_reflect, physics.restitution, physics.gravity, physics.wall_tangential — then
    // brings every disk to the current time and predicts every event afresh. Returns an error
    // (and changes nothing) for an unknown key, a value the scene validation refuses, or an
    // opening that would put disks outside the walls. scene() then holds the changed scene, so a
    // checkpoint saved afterwards rebuilds the changed world.
    std::string steer(const std::string& key, double value);
    const SceneDef& scene() const { return scene_; }

    // Test only: breaks the state as a bug would, between run()s, so that the tests can see each
    // watchdog stop a real run (tools/run/simulate.cpp reads IMPULSE_TEST_FAULT once, before the
    // run; nothing in the event loop looks at it). Overlap: the two closest disks are pushed 0.01 d
    // into each other, approaching. Outside: a disk is put in the corner of the cell grid that lies
    // outside the walls, moving out (a hopper; false for a world without such a corner).
    // NonFinite: the disks' mass becomes NaN, so the next impulse is. EnergyRise: every velocity
    // grows by 1%. Returns false when the fault cannot be made in this world.
    enum class TestFault { Overlap, Outside, NonFinite, EnergyRise };
    bool inject_test_fault(TestFault fault);

    // Checkpoints (engine/checkpoint.h): every piece of mutable state, so that load() on an
    // Engine built from the same scene continues exactly where save() was called. Call between
    // run()s (no window is half-filled then).
    void save(CheckpointWriter& out) const;
    void load(CheckpointReader& in);

    // Mutable access for the loop (engine_loop.h).
    template <class Config>
    friend class EventLoop;

private:
    void init(const std::vector<Vec2>& positions, const std::vector<Vec2>& velocities);
    template <class F>
    void with_loop(bool record, F&& f);

    SceneDef scene_;
    Geometry geometry_;
    EngineParams p_;
    std::vector<std::string> effects_;
    std::vector<DiskState> disk_;
    std::vector<double> t_last_;  // TC model: time of each disk's last collision
    std::vector<PendingEvent> pending_;
    Tournament queue_;
    CellGrid cells_;
    Vec2 grid_lo_{0, 0}, grid_hi_{0, 0};  // what cells_ was built over (kept when steering)
    Random rng_;
    EventCounts counts_;
    double now_ = 0, t_offset_ = 0;
    double max_overlap_ = 0;
    std::int64_t collisions_done_ = 0;
    std::int64_t stall_run_events_ = 0;
    std::vector<double> stall_ring_;  // times of the last stall_block collisions
    // The window's collision records: room for a whole window, allocated once and left
    // uninitialised (pages are touched only as records are written, as a reserve would), and the
    // number in use (a write and an increment per collision, where push_back kept a capacity
    // check and an out-of-line call).
    std::unique_ptr<CollisionRecord[]> records_;
    std::size_t records_room_ = 0, records_used_ = 0;
};

// The geometry does not hold the scene's disks (exit code 2 like any bad input).
class ValidationFailure : public std::runtime_error {
public:
    explicit ValidationFailure(ValidationError e)
        : std::runtime_error(e.message()), error(std::move(e)) {}
    ValidationError error;
};

}  // namespace impulse
