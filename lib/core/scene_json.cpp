#include "core/scene_json.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace proheart {
using nlohmann::json;

namespace {

// "a string", "an array", ... for messages.
std::string kind(const json& v) {
  const std::string t = v.type_name();
  const bool vowel = !t.empty() && std::string("aeiou").find(t[0]) != std::string::npos;
  return (vowel ? "an " : "a ") + t;
}

std::string shown(const json& v) {
  std::string s = v.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

}  // namespace

json parse_scene_text(const std::string& text, const std::string& source, int max_depth) {
  // The callback sees every array/object start with the number of containers around it, and
  // stops the parse before the document gets deeper than max_depth.
  const json::parser_callback_t depth_cap = [&](int depth, json::parse_event_t event, json&) {
    if ((event == json::parse_event_t::object_start || event == json::parse_event_t::array_start) &&
        depth >= max_depth)
      throw InputError(source, "", "nested deeper than " + std::to_string(max_depth) +
                                       " levels (not a scene)");
    return true;
  };
  try {
    return json::parse(text, depth_cap);
  } catch (const json::exception& e) {
    throw InputError(source, "", std::string("not valid JSON: ") + e.what());
  }
}

json load_scene_json(const std::filesystem::path& path, int max_depth) {
  std::ifstream f(path, std::ios::binary);
  PROHEART_REQUIRE(f, path.string(), "", "cannot open the scene file");
  std::stringstream ss;
  ss << f.rdbuf();
  PROHEART_REQUIRE(!f.bad(), path.string(), "", "cannot read the scene file");
  return parse_scene_text(ss.str(), path.string(), max_depth);
}

std::string scene_key_path(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string scene_index_path(const std::string& path, std::size_t index) {
  return path + "[" + std::to_string(index) + "]";
}

void check_keys(const json& obj, const std::set<std::string>& allowed, const std::string& source,
                const std::string& path) {
  PROHEART_REQUIRE(obj.is_object(), source, path, "expected a JSON object, got " << kind(obj));
  for (const auto& [k, v] : obj.items())
    if (!allowed.count(k)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw InputError(source, scene_key_path(path, k), "unknown key (expected one of: " + list + ")");
    }
}

bool SceneRange::contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string SceneRange::describe() const {
  auto num = [](double x) {
    std::ostringstream os;
    os << x;
    return os.str();
  };
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi)
    return "in " + std::string(lo_open ? "(" : "[") + num(lo) + ", " + num(hi) + (hi_open ? ")" : "]");
  if (has_lo) return (lo_open ? "> " : ">= ") + num(lo);
  if (has_hi) return (hi_open ? "< " : "<= ") + num(hi);
  return "finite";
}

std::optional<double> scene_optional_number(const json& obj, const std::string& key, const std::string& source,
                                            const std::string& path, const SceneRange& range) {
  if (!obj.is_object() || !obj.contains(key)) return std::nullopt;
  const std::string field = scene_key_path(path, key);
  const json& v = obj.at(key);
  PROHEART_REQUIRE(v.is_number(), source, field, "expected a number, got " << kind(v) << " " << shown(v));
  const double x = v.get<double>();
  PROHEART_REQUIRE(range.contains(x), source, field, "must be " << range.describe() << ", got " << x);
  return x;
}

double scene_number(const json& obj, const std::string& key, double def, const std::string& source,
                    const std::string& path, const SceneRange& range) {
  return scene_optional_number(obj, key, source, path, range).value_or(def);
}

long long scene_int(const json& obj, const std::string& key, long long def, const std::string& source,
                    const std::string& path, long long lo, long long hi) {
  if (!obj.is_object() || !obj.contains(key)) return def;
  const std::string field = scene_key_path(path, key);
  const json& v = obj.at(key);
  PROHEART_REQUIRE(v.is_number_integer(), source, field,
                   "expected an integer, got " << (v.is_number() ? std::string("the number") : kind(v)) << " "
                                               << shown(v));
  PROHEART_REQUIRE(!v.is_number_unsigned() ||
                       v.get<unsigned long long>() <= static_cast<unsigned long long>(hi),
                   source, field, "must be <= " << hi << ", got " << shown(v));
  const long long x = v.is_number_unsigned() ? static_cast<long long>(v.get<unsigned long long>())
                                              : v.get<long long>();
  PROHEART_REQUIRE(x >= lo && x <= hi, source, field, "must be in [" << lo << ", " << hi << "], got " << x);
  return x;
}

bool scene_bool(const json& obj, const std::string& key, bool def, const std::string& source,
                const std::string& path) {
  if (!obj.is_object() || !obj.contains(key)) return def;
  const json& v = obj.at(key);
  PROHEART_REQUIRE(v.is_boolean(), source, scene_key_path(path, key),
                   "expected true or false, got " << kind(v) << " " << shown(v));
  return v.get<bool>();
}

std::string scene_string(const json& obj, const std::string& key, const std::string& def,
                         const std::string& source, const std::string& path,
                         const std::set<std::string>& allowed) {
  if (!obj.is_object() || !obj.contains(key)) return def;
  const std::string field = scene_key_path(path, key);
  const json& v = obj.at(key);
  PROHEART_REQUIRE(v.is_string(), source, field, "expected a string, got " << kind(v) << " " << shown(v));
  std::string s = v.get<std::string>();
  if (!allowed.empty() && !allowed.count(s)) {
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    throw InputError(source, field, "unknown value \"" + s + "\" (expected one of: " + list + ")");
  }
  return s;
}

Vec3 scene_vec3(const json& obj, const std::string& key, const std::string& source, const std::string& path) {
  const std::string field = scene_key_path(path, key);
  PROHEART_REQUIRE(obj.is_object() && obj.contains(key), source, field, "missing (expected [x, y, z] in mm)");
  const json& v = obj.at(key);
  PROHEART_REQUIRE(v.is_array() && v.size() == 3, source, field,
                   "expected [x, y, z] in mm, got " << kind(v) << " " << shown(v));
  Vec3 c;
  for (int a = 0; a < 3; ++a) {
    const json& x = v[static_cast<std::size_t>(a)];
    PROHEART_REQUIRE(x.is_number(), source, scene_index_path(field, static_cast<std::size_t>(a)),
                     "expected a number, got " << kind(x) << " " << shown(x));
    c[a] = x.get<double>();
    PROHEART_REQUIRE(std::isfinite(c[a]), source, scene_index_path(field, static_cast<std::size_t>(a)),
                     "must be finite, got " << c[a]);
  }
  return c;
}

std::vector<int> scene_int_list(const json& obj, const std::string& key, const std::string& source,
                                const std::string& path, int lo, int hi) {
  std::vector<int> out;
  const json& a = scene_array(obj, key, source, path);
  const std::string field = scene_key_path(path, key);
  out.reserve(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    const json& v = a[i];
    const std::string f = scene_index_path(field, i);
    PROHEART_REQUIRE(v.is_number_integer(), source, f,
                     "expected an integer, got " << (v.is_number() ? std::string("the number") : kind(v)) << " "
                                                 << shown(v));
    PROHEART_REQUIRE(!v.is_number_unsigned() || v.get<unsigned long long>() <= static_cast<unsigned long long>(hi),
                     source, f, "must be <= " << hi << ", got " << shown(v));
    const long long x = v.is_number_unsigned() ? static_cast<long long>(v.get<unsigned long long>())
                                                : v.get<long long>();
    PROHEART_REQUIRE(x >= lo && x <= hi, source, f, "must be in [" << lo << ", " << hi << "], got " << x);
    out.push_back(static_cast<int>(x));
  }
  return out;
}

const json& scene_array(const json& obj, const std::string& key, const std::string& source,
                        const std::string& path) {
  static const json empty = json::array();
  if (!obj.is_object() || !obj.contains(key)) return empty;
  const json& v = obj.at(key);
  PROHEART_REQUIRE(v.is_array(), source, scene_key_path(path, key),
                   "expected an array, got " << kind(v) << " " << shown(v));
  return v;
}

const json& scene_object(const json& obj, const std::string& key, const std::string& source,
                         const std::string& path) {
  static const json empty = json::object();
  if (!obj.is_object() || !obj.contains(key)) return empty;
  const json& v = obj.at(key);
  PROHEART_REQUIRE(v.is_object(), source, scene_key_path(path, key),
                   "expected a JSON object, got " << kind(v) << " " << shown(v));
  return v;
}

}  // namespace proheart
