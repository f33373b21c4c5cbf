// Scene JSON: parsed as simulate-heart parses it (the EP part, then the mechanics part).
#include <nlohmann/json.hpp>

#include "core/scene_json.h"
#include "ep/scene.h"
#include "fuzz_support.h"
#include "mechanics/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return proheart::fuzz::expect_input_error_only([&] {
    const auto path = proheart::fuzz::write_input(data, size, "scene.json");
    const nlohmann::json scene = proheart::load_scene_json(path);
    (void)proheart::parse_ep_scene(scene, path.string(), proheart::mechanics_scene_keys());
    (void)proheart::parse_mechanics_scene(scene, path.string());
  });
}
