// libFuzzer harness: SceneConfig::parse() (yaml-cpp, every key of the scene file, validation) as
// if the text were a scene file in config/scenes/, so the seeds' relative and package:// paths
// resolve. Any exception other than hood_cloth::Error is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_common.h"
#include "hood_cloth/sim/scene_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const hood_cloth::SceneConfig scene =
        hood_cloth::SceneConfig::parse(text, HOOD_SOURCE_DIR "/config/scenes/fuzz.yaml");
    scene.validate();
    hood_cloth::fuzz::accepted("scene");
  } catch (const hood_cloth::Error& e) {
    hood_cloth::fuzz::rejected(e);
  }
  return 0;
}
