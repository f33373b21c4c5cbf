#pragma once
// Reading scene files (JSON) the same way in every module: a depth-capped loader and typed,
// range-checked getters whose errors are InputError naming the scene file and the key path
// ("stimuli[0].onset_ms"). Every module that owns scene keys (lib/ep, lib/mechanics, ...)
// parses its part with these, so a value of the wrong JSON type anywhere is an InputError,
// never a raw nlohmann::json type_error.
//
// Paths: `path` is where `obj` sits in the scene ("" at the top level, "outputs",
// "stimuli[2]"); the error names scene_key_path(path, key). A missing key gives the default;
// a present one must have the right type and lie in range (NaN and +-inf never do).
//
//   const json scene = load_scene_json("beat.json");
//   check_keys(scene, {"dt_ms", "stimuli"}, "beat.json", "");
//   const double dt = scene_number(scene, "dt_ms", 0.5, "beat.json", "", SceneRange::positive());

#include <filesystem>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/types.h"

namespace proheart {

/// Deepest nesting of arrays/objects a scene may have (the top-level object is depth 1).
inline constexpr int kSceneMaxDepth = 64;

/// Parses `text` as JSON; InputError(source, "", ...) if it is not valid JSON or nests deeper
/// than `max_depth` (rejected while parsing, so a 300,000-deep file never reaches the stack).
nlohmann::json parse_scene_text(const std::string& text, const std::string& source,
                                int max_depth = kSceneMaxDepth);

/// Reads and parses a JSON file as parse_scene_text does; InputError naming the file if it
/// cannot be read.
nlohmann::json load_scene_json(const std::filesystem::path& path, int max_depth = kSceneMaxDepth);

/// "a" + "b" -> "a.b"; "" + "b" -> "b".
std::string scene_key_path(const std::string& path, const std::string& key);
/// "stimuli" + 2 -> "stimuli[2]".
std::string scene_index_path(const std::string& path, std::size_t index);

/// `obj` must be a JSON object whose keys are all in `allowed`; InputError naming `path`
/// ("expected a JSON object") or the unknown key (listing the allowed ones) otherwise.
void check_keys(const nlohmann::json& obj, const std::set<std::string>& allowed,
                const std::string& source, const std::string& path);

/// A range of numbers: [lo, hi] with either end open. Finite values only.
struct SceneRange {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  static SceneRange any() { return {}; }
  /// (0, hi]
  static SceneRange positive(double hi = std::numeric_limits<double>::infinity()) {
    return {0.0, hi, true, false};
  }
  /// [0, hi]
  static SceneRange non_negative(double hi = std::numeric_limits<double>::infinity()) {
    return {0.0, hi, false, false};
  }
  /// [lo, hi]
  static SceneRange closed(double lo, double hi) { return {lo, hi, false, false}; }
  bool contains(double v) const;
  /// "> 0", ">= 0", "in (0, 1]", "<= 5", "finite".
  std::string describe() const;
};

/// Number at obj[key], or `def` if absent; InputError if it is not a number or outside `range`.
double scene_number(const nlohmann::json& obj, const std::string& key, double def,
                    const std::string& source, const std::string& path,
                    const SceneRange& range = SceneRange::any());
/// The same without a default: nullopt if absent.
std::optional<double> scene_optional_number(const nlohmann::json& obj, const std::string& key,
                                            const std::string& source, const std::string& path,
                                            const SceneRange& range = SceneRange::any());

/// Integer at obj[key] (a JSON integer: 2.5 and "2" are errors), or `def`; in [lo, hi].
long long scene_int(const nlohmann::json& obj, const std::string& key, long long def,
                    const std::string& source, const std::string& path,
                    long long lo = std::numeric_limits<long long>::min(),
                    long long hi = std::numeric_limits<long long>::max());

/// Boolean at obj[key] (true/false, not 0/1), or `def`.
bool scene_bool(const nlohmann::json& obj, const std::string& key, bool def,
                const std::string& source, const std::string& path);

/// String at obj[key], or `def`; if `allowed` is not empty the value must be one of them.
std::string scene_string(const nlohmann::json& obj, const std::string& key, const std::string& def,
                         const std::string& source, const std::string& path,
                         const std::set<std::string>& allowed = {});

/// Required [x, y, z] of three finite numbers at obj[key] (mm for positions); InputError
/// naming the key if absent, not an array of 3 or not numbers.
Vec3 scene_vec3(const nlohmann::json& obj, const std::string& key, const std::string& source,
                const std::string& path);

/// Array of integers at obj[key] (empty if absent), each in [lo, hi].
std::vector<int> scene_int_list(const nlohmann::json& obj, const std::string& key,
                                const std::string& source, const std::string& path,
                                int lo = std::numeric_limits<int>::min(),
                                int hi = std::numeric_limits<int>::max());

/// The array at obj[key] (an empty array if absent); InputError if present and not an array.
const nlohmann::json& scene_array(const nlohmann::json& obj, const std::string& key,
                                  const std::string& source, const std::string& path);
/// The object at obj[key] (an empty object if absent); InputError if present and not an object.
const nlohmann::json& scene_object(const nlohmann::json& obj, const std::string& key,
                                   const std::string& source, const std::string& path);

}  // namespace proheart
