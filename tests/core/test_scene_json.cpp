// core/scene_json: the scene loader's depth cap and its errors naming the file, and the typed
// getters' type and range checks naming the key path.

#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"
#include "core/scene_json.h"
#include "test_support.h"

namespace proheart {
namespace {

using nlohmann::json;
const std::string kSrc = "scene.json";

using test::input_error;

TEST(SceneJson, LoaderCapsTheDepthAndNamesTheFile) {
  auto nested = [](int depth) {  // an object holding arrays: `depth` containers in all
    return "{\"a\": " + std::string(static_cast<std::size_t>(depth - 1), '[') +
           std::string(static_cast<std::size_t>(depth - 1), ']') + "}";
  };
  EXPECT_NO_THROW(parse_scene_text(nested(kSceneMaxDepth), kSrc));
  InputError e = input_error([&] { parse_scene_text(nested(kSceneMaxDepth + 1), kSrc); }, "depth 65");
  EXPECT_EQ(e.file(), kSrc);
  EXPECT_NE(std::string(e.what()).find("nested deeper than 64"), std::string::npos) << e.what();
  // 300,000 levels (a stack overflow before the cap), from a file.
  const auto d = test::temp_dir();
  const auto deep = d / "deep.json";
  std::ofstream(deep) << std::string(300000, '[') << std::string(300000, ']');
  e = input_error([&] { load_scene_json(deep); }, "deep file");
  EXPECT_EQ(e.file(), deep.string());
  EXPECT_NE(std::string(e.what()).find("nested deeper"), std::string::npos) << e.what();
  const auto bad = d / "bad.json";
  std::ofstream(bad) << "{\"dt_ms\": ";
  e = input_error([&] { load_scene_json(bad); }, "truncated file");
  EXPECT_EQ(e.file(), bad.string());
  EXPECT_NE(std::string(e.what()).find("not valid JSON"), std::string::npos) << e.what();
  e = input_error([&] { load_scene_json(d / "missing.json"); }, "missing file");
  EXPECT_EQ(e.file(), (d / "missing.json").string());
  const auto good = d / "good.json";
  std::ofstream(good) << R"({"dt_ms": 0.25, "stimuli": [{"nodes": [1]}]})";
  const json j = load_scene_json(good);
  EXPECT_EQ(j["dt_ms"].get<double>(), 0.25);
  EXPECT_EQ(j["stimuli"][0]["nodes"][0].get<int>(), 1);
}

TEST(SceneJson, HelpersCheckTypeAndRange) {
  const json o = parse_scene_text(R"({"x": 2, "f": 2.5, "s": "a", "b": false, "n": [1, 2], "big": 18446744073709551615})", kSrc);
  EXPECT_EQ(scene_number(o, "x", 0, kSrc, "p", SceneRange::closed(0, 2)), 2);
  EXPECT_EQ(scene_number(o, "missing", 7, kSrc, "p"), 7);
  EXPECT_EQ(input_error([&] { scene_number(o, "x", 0, kSrc, "p", SceneRange{0, 2, false, true}); }, "x<2").field(), "p.x");
  EXPECT_EQ(scene_int(o, "x", 0, kSrc, "", 0, 5), 2);
  EXPECT_EQ(input_error([&] { scene_int(o, "f", 0, kSrc, ""); }, "f int").field(), "f");
  EXPECT_EQ(input_error([&] { scene_int(o, "big", 0, kSrc, ""); }, "big").field(), "big");
  EXPECT_EQ(input_error([&] { scene_int(o, "x", 0, kSrc, "", 3, 5); }, "x>=3").field(), "x");
  EXPECT_EQ(scene_string(o, "s", "", kSrc, "", {"a", "b"}), "a");
  EXPECT_EQ(input_error([&] { scene_string(o, "s", "", kSrc, "", {"b"}); }, "s in {b}").field(), "s");
  EXPECT_FALSE(scene_bool(o, "b", true, kSrc, ""));
  EXPECT_EQ(scene_int_list(o, "n", kSrc, "q"), (std::vector<int>{1, 2}));
  EXPECT_EQ(input_error([&] { scene_int_list(o, "n", kSrc, "q", 0, 1); }, "n<=1").field(), "q.n[1]");
  EXPECT_EQ(input_error([&] { scene_vec3(o, "n", kSrc, ""); }, "vec3").field(), "n");
  EXPECT_EQ(input_error([&] { check_keys(o, {"x"}, kSrc, "top"); }, "keys").field(), "top.b");
  EXPECT_EQ(SceneRange::positive().describe(), "> 0");
  EXPECT_EQ(SceneRange::positive(1).describe(), "in (0, 1]");
  EXPECT_EQ(SceneRange::non_negative().describe(), ">= 0");
}

}  // namespace
}  // namespace proheart
