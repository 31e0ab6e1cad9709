#include "run/stages.h"

#include <cmath>

namespace impulse::cli {

render::FrameStyle frame_style(const OutputDef& o) {
    render::FrameStyle st;
    st.width = static_cast<int>(o.width);
    st.height = static_cast<int>(o.height);
    st.antialias = o.antialias == FrameAntialias::None    ? render::Antialias::None
                   : o.antialias == FrameAntialias::Msaa4 ? render::Antialias::Msaa4
                                                          : render::Antialias::Smooth;
    st.colour_by = o.colour_by == FrameColour::Speed     ? render::ColourBy::Speed
                   : o.colour_by == FrameColour::Impulse ? render::ColourBy::Impulse
                                                         : render::ColourBy::Class;
    st.colour_max = o.colour_max;
    return st;
}

render::SceneView scene_view(const SceneDef& scene, const Geometry& g) {
    render::SceneView v;
    v.lo = g.lo;
    v.hi = g.hi;
    v.walls = g.walls;
    v.periodic = g.periodic;
    v.diameter = scene.particles.diameter;
    // Speeds in units of sqrt(g d); a box without gravity uses its thermal speed sqrt(T/m).
    v.speed_scale = scene.physics.gravity > 0
                        ? std::sqrt(scene.physics.gravity * scene.particles.diameter)
                        : std::sqrt(scene.particles.temperature / scene.particles.mass);
    return v;
}

}  // namespace impulse::cli
