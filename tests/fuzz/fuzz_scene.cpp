// libFuzzer target for the scene reader and validation: any bytes, read as a scene file, must
// give either a one-line error or a valid scene whose resolved TOML reads back as the same scene.
// Never an escaped exception, a crash, or an error message with more than one line.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "run/scene_file.h"
#include "scene_keys.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    const impulse::cli::SceneResult r = impulse::cli::load_scene_text(text, "fuzz.toml");
    if (!r.error.empty()) {
        if (r.error.find('\n') != std::string::npos) std::abort();
        return 0;
    }
    if (impulse::validate(r.scene)) std::abort();  // accepted but invalid
    const std::string toml = impulse::scene_to_toml(r.scene);
    const impulse::cli::SceneResult back = impulse::cli::load_scene_text(toml, "resolved.toml");
    if (!back.error.empty() || impulse::scene_to_toml(back.scene) != toml) std::abort();
    return 0;
}
