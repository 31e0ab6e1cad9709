// libFuzzer target for the checkpoint reader: any bytes, sealed with a valid checksum first (so
// that mutations reach the section parsers instead of stopping at the seal), read as
// `impulse run --resume` reads them: the magic, the scene as TOML, the engine built from that
// scene, the observers and the stages' sections `impulse run` gives it, then every section into them. Each input
// must end in a one-line refusal or a loaded run: never a crash, an escaped exception, a
// multi-line message, or an allocation the input's own size does not bound (libFuzzer's RSS and
// malloc limits catch those). tools/fuzz.sh seeds it with real checkpoints made at fuzz time.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>

#include "checkpoint.h"
#include "engine.h"
#include "run/run_state.h"
#include "run/scene_file.h"

namespace {
void one_line(const std::string& message) {
    if (message.empty() || message.find('\n') != std::string::npos) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace impulse;
    using namespace impulse::cli;
    std::string bytes(reinterpret_cast<const char*>(data), size);
    const std::uint64_t seal = checkpoint_checksum(bytes.data(), bytes.size());
    bytes.append(reinterpret_cast<const char*>(&seal), sizeof seal);
    std::string toml;
    try {
        CheckpointReader head(bytes);
        if (head.str() != kCheckpointMagic) return 0;
        toml = head.str();
    } catch (const CheckpointError& e) {
        one_line(e.what());
        return 0;
    }
    const SceneResult scene = load_scene_text(toml, "checkpoint.bin");
    if (!scene.error.empty()) {
        one_line(scene.error);
        return 0;
    }
    // Building the world costs what its scene asks for (validate bounds that); keep inputs quick.
    if (scene.scene.particles.count > 4096) return 0;
    std::unique_ptr<Engine> engine;
    try {
        engine = std::make_unique<Engine>(scene.scene);
    } catch (const ValidationFailure& f) {
        one_line(f.error.message());
        return 0;
    }
    BoundedQueue<Snapshot> frames(16), trajectory(16);
    std::vector<BoundedQueue<Snapshot>*> queues;
    if (scene.scene.output.movie || scene.scene.output.frames) queues.push_back(&frames);
    if (scene.scene.output.trajectory != "none") queues.push_back(&trajectory);
    RunObservers observers = make_observers(scene.scene, *engine, queues);
    // The stages' sections, as assemble_pipeline gives the scene its stages.
    FrameCheckpoint frame_section;
    XyzCheckpoint xyz;
    VtpCheckpoint vtp;
    std::vector<CheckpointSection*> sections{&frame_section};
    if (scene.scene.output.trajectory == "xyz") sections.push_back(&xyz);
    if (scene.scene.output.trajectory == "vtp") sections.push_back(&vtp);
    RunProgress progress;
    try {
        CheckpointReader in(bytes);
        read_checkpoint_state(in, scene.scene, progress, *engine, observers.list, sections);
    } catch (const CheckpointError& e) {
        one_line(e.what());
    }
    return 0;
}
