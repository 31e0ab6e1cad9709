// Draws one Snapshot as a picture of the hopper (or box): walls, the sieve, and every disk,
// frequently colliding disks coloured as in the paper's Fig. 2a,b and rare ones grey; or every
// disk coloured by speed or by its last impulse. Above the scene a band of labels, which covers
// no disk and no wall: the time and event, the hopper's opening and v_f measured so far, and
// the legend (the two classes' colours, or the colour scale with its quantity and range).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "canvas.h"
#include "snapshot.h"
#include "walls.h"

namespace impulse::render {

enum class ColourBy : std::uint8_t { Class, Speed, Impulse };

struct FrameStyle {
    int width = 0;     // pixels; 0: from height and the scene's aspect ratio
    int height = 1280;
    Antialias antialias = Antialias::Smooth;
    ColourBy colour_by = ColourBy::Class;
    // Upper end of the colour scale for Speed (units of sqrt(g d)) or Impulse (units of <I>);
    // 0: Speed uses 4 sqrt(g d) (a disk falling 8 d), Impulse 3 <I>.
    double colour_max = 0;
    // The label band above the scene (time, opening and v_f, legend; needs the font). The frame
    // keeps its height and the scene is drawn below the band; frames too small for it (the band
    // would take more than a quarter of the height) get none.
    bool show_time = true;
};

// What the renderer knows of the scene: its bounds and walls. Nothing else of the engine.
struct SceneView {
    Vec2 lo{0, 0}, hi{1, 1};
    std::vector<Wall> walls;
    bool periodic = false;
    double diameter = 1;
    double speed_scale = 1;  // sqrt(g d), or the thermal speed in a box without gravity
    double mean_impulse = 1; // for ColourBy::Impulse
};

// Frame size for a scene: `style.width` or, when 0, the scene's aspect at `style.height` less
// the label band, both rounded up to even numbers (yuv420p needs them even).
void frame_size(const SceneView& view, const FrameStyle& style, int& width, int& height);

// Height in pixels of the label band of a frame `height` pixels high (0: none), and the size of
// its text: rows of 1.5 font sizes, one for the time, one for a hopper's opening and v_f (a
// scene with a sieve), one for the legend.
float label_band_height(const SceneView& view, const FrameStyle& style, int height);
float label_font_size(int height);

class DiskRenderer {
public:
    DiskRenderer(SceneView view, FrameStyle style);
    void draw(Canvas& canvas, const Snapshot& snapshot, Image& out);
    // Queues the frame's primitives on the canvas without ending it (the caller ends it, e.g.
    // with Canvas::end_frame for a yuv read-back).
    void draw_only(Canvas& canvas, const Snapshot& snapshot);
    int width() const { return width_; }
    int height() const { return height_; }

private:
    P2 to_pixels(const Vec2& r) const;
    Rgba colour_of(const Snapshot& s, std::size_t i) const;
    void label_band(Canvas& canvas, const Snapshot& s) const;
    void legend(Canvas& canvas, float x, float y, float font) const;
    SceneView view_;
    FrameStyle style_;
    int width_ = 0, height_ = 0;
    double scale_ = 1;  // pixels per unit length
    double x0_ = 0, y0_ = 0;
    float band_ = 0;       // label band height, pixels
    double opening_ = 0;   // the sieve's length in diameters; 0: no sieve (a box)
};

// Colour map for scalar colouring: perceptually ordered, dark blue -> green -> yellow
// (control points of matplotlib's viridis). t in [0, 1].
Rgba viridis(double t);

inline constexpr Rgba kRare{178, 178, 178, 255};
inline constexpr Rgba kRareEdge{110, 110, 110, 255};
inline constexpr Rgba kFrequent{214, 39, 40, 255};
inline constexpr Rgba kFrequentEdge{120, 16, 16, 255};
inline constexpr Rgba kWall{40, 40, 40, 255};
inline constexpr Rgba kSieve{31, 119, 180, 255};
inline constexpr Rgba kBackground{255, 255, 255, 255};

}  // namespace impulse::render
