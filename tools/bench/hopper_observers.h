// The observers the hopper cases of `impulse bench events` and `bench effects` attach, and
// impulse_engine_driver --observe 1 with them: the flow velocity in the band 1 to 6 d above the
// funnel (the scene's default analysis.flow_window_bottom/top), and the impulse record, by
// default without clusters. Header only, engine types only, so the driver, which links nothing
// but the engine, measures exactly what the benches measure.
#pragma once
#include <cstdint>

#include "engine.h"
#include "observe/flow.h"
#include "observe/measurements.h"

namespace impulse {

struct HopperObservers {
    FlowObserver flow;
    Measurements impulses;
    HopperObservers(const Engine& e, std::int64_t expected_collisions, bool record_impulses = true,
                    bool clusters = false)
        : flow(e.geometry().funnel_top + 1, e.geometry().funnel_top + 6),
          impulses(config(record_impulses, clusters, expected_collisions), e.size()) {}

private:
    static MeasureConfig config(bool record_impulses, bool clusters, std::int64_t expected) {
        MeasureConfig mc;
        mc.impulses = record_impulses;
        mc.clusters = clusters;
        mc.expected_collisions = expected;
        return mc;
    }
};

}  // namespace impulse
