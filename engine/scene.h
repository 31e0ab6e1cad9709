// SceneDef: the plain, validated description of a run. Defaults are the paper's (Ferguson, Fisher,
// Chakraborty 2004) where it states them and documented proposals where it does not (docs/physics.md;
// README "Scene keys"). The parser (tools/scene_file) only fills these records; the
// engine is built from them once and never sees the parser.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace impulse {

enum class SceneKind { Hopper, Box };
enum class Regularise { TC, Cutoff, None };
enum class InjectVelocity { Exit, Rest };
enum class StartState { Pile, Lattice };
enum class BinScale { Linear, Log };
enum class ClusterLink { Collision, Contact };
enum class FrequentRule { Rate, Count };
enum class FrameColour { Class, Speed, Impulse };
enum class FrameAntialias { None, Smooth, Msaa4 };

struct SceneSection {
    SceneKind kind = SceneKind::Hopper;
};

struct ParticlesDef {
    std::int64_t count = 500;
    double diameter = 1.0;
    double mass = 1.0;
    double packing_fraction = 0.5;  // box only: sets the box side
    double temperature = 1.0;       // box only: initial T = KE/(N-1), zero total momentum
};

// Hopper size is not given by the paper; these follow docs/physics.md §6 (20 d wide, 40 d straight
// section, 60 degree funnel). All lengths in disk diameters.
struct HopperDef {
    double width = 20.0;         // inner width of the vertical section
    double height = 40.0;        // height of the vertical section above the funnel
    double funnel_angle = 60.0;  // degrees from the horizontal
    // Width of the opening (the sieve) at the bottom: 9 d gives v_f = 1.0 sqrt(g d), the
    // paper's slower flow (0.96), inside the range it measured (0.96 to 2.03).
    double opening = 9.0;
    double sieve_reflect = 0.4;  // probability p that the sieve reflects a disk
    double sieve_restitution = 1.0;
    InjectVelocity inject_velocity = InjectVelocity::Exit;  // (0, v_y at exit) or rest
    double inject_below_ceiling = 1.0;  // injection line, below the ceiling
};

struct PhysicsDef {
    double gravity = 1.0;              // |g| in units of g
    double gravity_direction = -90.0;  // degrees from +x; -90 is straight down
    double restitution = 0.9;          // disk-disk, mu
    double wall_restitution = 1.0;     // normal, e_w (docs/physics.md §2)
    double wall_tangential = 0.9;      // tangential, beta_w
    Regularise regularise = Regularise::TC;
    // TC model: elastic if a partner collided less than tc ago. 1e-6 by the convergence study
    // (impulse bench convergence; docs/statistics.md): at openings 7 to 14.5 d its ratio,
    // P(I_min), S_max and v_f are within 1.4 standard errors of no remedy over 32 seeds, while
    // 1e-4 (the first proposal) raised the ratio by up to 8.7 (z = 5) and 1e-5 by 2.8.
    double tc = 1e-6;
    double v_cutoff = 1e-4;  // cutoff model: elastic if the normal speed is below v_cutoff
};

struct RunDef {
    std::int64_t events = 2000000;  // collisions in all, the discarded ones included
    std::int64_t discard = 150000;  // first collisions not measured
    // The discard also lasts at least this much simulated time, and until this many times N
    // disks have left through the sieve (hopper): measured in the flow's own units, so that a
    // slow flow is not measured while still in its start-up transient (one replacement: the
    // initial lattice has been flushed through; measured transients at 6 and 9 d openings were
    // shorter than that).
    double discard_time = 0;
    double discard_replacements = 1;
    std::uint64_t seed = 1;
    double initial_speed = 0.5;  // hopper: rms speed of the initial random velocities
    // Hopper: how the disks are placed at t = 0: a square lattice at 1.1 d (a gas that falls and
    // packs under gravity), or a pile deposited disk by disk under gravity. Measured at 9 d over
    // 8 seeds (docs/statistics.md, "Steady state"), the lattice reaches the steady flow velocity
    // after 1.25e5 collisions and the pile only after 3.75e5: a pile at rest must dilate before
    // it flows. So the lattice stays the default; the replacement discard covers both.
    StartState start = StartState::Lattice;
};

struct AnalysisDef {
    bool impulses = true;
    double frequent_factor = 50.0;
    // How a window's frequent colliders are counted: a disk's rate n_i / dt above
    // 1/(factor tau_bar), dt the window's duration (rate), or its count n_i above the window's
    // collisions / factor, i.e. more than 20 in a window of 1000 (count: the paper's wording, "a
    // fixed count in 1000 events"). They differ in windows shorter or longer than average.
    FrequentRule frequent_rule = FrequentRule::Rate;
    std::int64_t window = 1000;
    bool clusters = true;
    ClusterLink cluster_link = ClusterLink::Collision;
    double contact_distance = 1.1;  // d, for cluster_link = "contact"
    double i_min = 0.0075;
    BinScale bins = BinScale::Linear;
    std::int64_t bin_count = 400;
    double i_max = 8.0;
    bool flow = true;
    // Flow velocity window: disks whose centre lies this far above the top of the funnel.
    double flow_window_bottom = 1.0;
    double flow_window_top = 6.0;
};

struct OutputDef {
    std::int64_t snapshot_every = 1000;
    bool movie = true;
    bool frames = false;
    bool plots = true;
    std::int64_t frame_every = 1;    // a PNG for every n-th snapshot
    std::int64_t width = 0;          // 0: from the height and the scene's aspect ratio
    std::int64_t height = 1280;
    std::int64_t fps = 30;
    std::string video_preset = "superfast";  // libx264 preset: speed against file size (render/video.h)
    std::int64_t video_crf = 25;              // libx264 constant quality, 0 (lossless) .. 51
    FrameColour colour_by = FrameColour::Class;
    double colour_max = 0;           // top of the speed / impulse colour scale; 0: 4 sqrt(g d), 3 <I>
    FrameAntialias antialias = FrameAntialias::Smooth;
    std::string trajectory = "none";
};

struct SceneDef {
    SceneSection scene;
    ParticlesDef particles;
    HopperDef hopper;
    PhysicsDef physics;
    RunDef run;
    AnalysisDef analysis;
    OutputDef output;
};

// One line naming the key and why (exit code 2 in the CLI).
struct ValidationError {
    std::string key;
    std::string reason;
    std::string message() const { return key + ": " + reason; }
};

// Checks everything that can be checked without building the world; the geometric checks that
// need the hopper (does N fit) are done by the builder and reported the same way.
std::optional<ValidationError> validate(const SceneDef& scene);

// Do disks leave this scene (a hopper whose sieve lets some through)?
bool disks_leave(const SceneDef& scene);

// Is the discard over after `collisions` collisions, at simulated time `time`, with `exits` disks
// having left through the sieve (of `disks`)? run.discard and discard_time must be reached, and
// where disks leave (`leaves`) discard_replacements too; where none leave it does not apply.
bool discard_complete(const RunDef& run, bool leaves, std::int64_t collisions, double time, std::int64_t exits,
                      std::size_t disks);

// Side of the periodic box for a box scene: N pi d^2 / 4 = eta L^2.
double box_side(const SceneDef& scene);

// Does any collision of this scene lose energy?
bool dissipative(const SceneDef& scene);

// The physical effects a scene switches on, by name; summary.json lists them.
std::vector<std::string> effects(const SceneDef& scene);

}  // namespace impulse
