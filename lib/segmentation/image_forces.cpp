// Image forces on a heart model's surface nodes, and their time-continuous field (see
// image_forces.h for the method, units and conventions).

#include "segmentation/image_forces.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>

#include "core/error.h"
#include "core/log.h"

namespace proheart {

namespace {

int region_index(const std::string& name) {
  for (std::size_t r = 0; r < kForceRegions.size(); ++r)
    if (kForceRegions[r] == name) return static_cast<int>(r);
  return -1;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Robust standard deviation: 1.4826 times the median absolute deviation.
double robust_sigma(const std::vector<double>& v) {
  const double m = median(v);
  std::vector<double> d;
  d.reserve(v.size());
  for (double x : v) d.push_back(std::abs(x - m));
  return 1.4826 * median(d);
}

// Trilinear interpolation of a float image at a continuous index u; false outside the grid.
bool trilinear(const Image3<float>& img, const Vec3& u, float& out) {
  const Vec3i d = img.dims();
  if (!(u.x() >= 0 && u.y() >= 0 && u.z() >= 0 && u.x() <= d.x() - 1 && u.y() <= d.y() - 1 && u.z() <= d.z() - 1))
    return false;
  int i0[3];
  double w[3];
  for (int a = 0; a < 3; ++a) {
    i0[a] = std::min(static_cast<int>(std::floor(u[a])), std::max(d[a] - 2, 0));
    w[a] = d[a] > 1 ? u[a] - i0[a] : 0.0;
  }
  const int i1x = std::min(i0[0] + 1, d.x() - 1), i1y = std::min(i0[1] + 1, d.y() - 1),
            i1z = std::min(i0[2] + 1, d.z() - 1);
  auto at = [&](int i, int j, int k) { return static_cast<double>(img(i, j, k)); };
  const double c00 = at(i0[0], i0[1], i0[2]) * (1 - w[0]) + at(i1x, i0[1], i0[2]) * w[0];
  const double c10 = at(i0[0], i1y, i0[2]) * (1 - w[0]) + at(i1x, i1y, i0[2]) * w[0];
  const double c01 = at(i0[0], i0[1], i1z) * (1 - w[0]) + at(i1x, i0[1], i1z) * w[0];
  const double c11 = at(i0[0], i1y, i1z) * (1 - w[0]) + at(i1x, i1y, i1z) * w[0];
  const double c0 = c00 * (1 - w[1]) + c10 * w[1], c1 = c01 * (1 - w[1]) + c11 * w[1];
  out = static_cast<float>(c0 * (1 - w[2]) + c1 * w[2]);
  return true;
}

Vec3 to_index(const PreparedFrame& f, const Vec3& x) { return f.to_index * x + f.to_index_offset; }

void check_region_params(const RegionForceParams& r, const std::string& source, const std::string& path) {
  PROHEART_REQUIRE(std::isfinite(r.weight) && r.weight >= 0, source, path + ".weight", "must be >= 0, got " << r.weight);
  PROHEART_REQUIRE(std::isfinite(r.search_range_mm) && r.search_range_mm > 0, source, path + ".search_range_mm",
                   "must be > 0 mm, got " << r.search_range_mm);
  PROHEART_REQUIRE(r.polarity == -1 || r.polarity == 0 || r.polarity == 1, source, path + ".polarity",
                   "must be -1, 0 (from the image) or +1, got " << r.polarity);
}

}  // namespace

std::map<std::string, RegionForceParams> ImageForceParams::default_regions() {
  std::map<std::string, RegionForceParams> m;
  for (const auto& r : kForceRegions) m[r] = RegionForceParams{};
  m["base"].enabled = false;
  return m;
}

void validate_image_force_params(const ImageForceParams& p, const std::string& source) {
  auto positive = [&](double v, const char* key) {
    PROHEART_REQUIRE(std::isfinite(v) && v > 0, source, key, "must be > 0, got " << v);
  };
  PROHEART_REQUIRE(std::isfinite(p.smoothing_sigma_mm) && p.smoothing_sigma_mm >= 0, source, "smoothing_sigma_mm",
                   "must be >= 0 mm, got " << p.smoothing_sigma_mm);
  positive(p.stiffness_kPa_per_mm, "stiffness_kPa_per_mm");
  positive(p.sample_step_mm, "sample_step_mm");
  positive(p.probe_mm, "probe_mm");
  positive(p.outside_probe_mm, "outside_probe_mm");
  positive(p.max_distance_mm, "max_distance_mm");
  positive(p.min_search_range_mm, "min_search_range_mm");
  positive(p.shrink_evaluations, "shrink_evaluations");
  PROHEART_REQUIRE(std::isfinite(p.update_interval_ms) && p.update_interval_ms >= 0, source, "update_interval_ms",
                   "must be >= 0 ms, got " << p.update_interval_ms);
  PROHEART_REQUIRE(std::isfinite(p.min_contrast_to_noise) && p.min_contrast_to_noise >= 0, source,
                   "min_contrast_to_noise", "must be >= 0, got " << p.min_contrast_to_noise);
  PROHEART_REQUIRE(p.gradient_fraction > 0 && p.gradient_fraction < 1, source, "gradient_fraction",
                   "must be in (0, 1), got " << p.gradient_fraction);
  PROHEART_REQUIRE(p.min_cosine >= -1 && p.min_cosine <= 1, source, "min_cosine",
                   "must be in [-1, 1], got " << p.min_cosine);
  PROHEART_REQUIRE(p.smoothing_iterations >= 0 && p.smoothing_iterations <= 100, source, "smoothing_iterations",
                   "must be in [0, 100], got " << p.smoothing_iterations);
  for (const auto& [name, r] : p.regions) {
    PROHEART_REQUIRE(region_index(name) >= 0, source, "regions." + name,
                     "unknown region (expected lv_endo, rv_endo, epi or base)");
    check_region_params(r, source, "regions." + name);
  }
}

void image_force_params_from_json(const nlohmann::json& j, ImageForceParams& p, const std::string& source) {
  PROHEART_REQUIRE(j.is_object(), source, "", "the image-force parameters must be a JSON object");
  auto number = [&](const nlohmann::json& v, const std::string& key) {
    PROHEART_REQUIRE(v.is_number(), source, key, "must be a number, got " << v.dump());
    return v.get<double>();
  };
  for (const auto& [key, v] : j.items()) {
    if (key == "smoothing_sigma_mm") p.smoothing_sigma_mm = number(v, key);
    else if (key == "stiffness_kPa_per_mm") p.stiffness_kPa_per_mm = number(v, key);
    else if (key == "sample_step_mm") p.sample_step_mm = number(v, key);
    else if (key == "gradient_fraction") p.gradient_fraction = number(v, key);
    else if (key == "min_cosine") p.min_cosine = number(v, key);
    else if (key == "probe_mm") p.probe_mm = number(v, key);
    else if (key == "outside_probe_mm") p.outside_probe_mm = number(v, key);
    else if (key == "max_distance_mm") p.max_distance_mm = number(v, key);
    else if (key == "min_search_range_mm") p.min_search_range_mm = number(v, key);
    else if (key == "shrink_evaluations") p.shrink_evaluations = number(v, key);
    else if (key == "min_contrast_to_noise") p.min_contrast_to_noise = number(v, key);
    else if (key == "update_interval_ms") p.update_interval_ms = number(v, key);
    else if (key == "smoothing_iterations") {
      PROHEART_REQUIRE(v.is_number_integer(), source, key, "must be an integer, got " << v.dump());
      p.smoothing_iterations = v.get<int>();
    } else if (key == "regions") {
      PROHEART_REQUIRE(v.is_object(), source, key, "must be an object {region: {...}}");
      for (const auto& [name, rj] : v.items()) {
        const std::string path = "regions." + name;
        PROHEART_REQUIRE(region_index(name) >= 0, source, path, "unknown region (expected lv_endo, rv_endo, epi or base)");
        PROHEART_REQUIRE(rj.is_object(), source, path, "must be an object");
        RegionForceParams& r = p.regions[name];
        for (const auto& [rk, rv] : rj.items()) {
          const std::string rpath = path + "." + rk;
          if (rk == "enabled") {
            PROHEART_REQUIRE(rv.is_boolean(), source, rpath, "must be true or false, got " << rv.dump());
            r.enabled = rv.get<bool>();
          } else if (rk == "weight") r.weight = number(rv, rpath);
          else if (rk == "search_range_mm") r.search_range_mm = number(rv, rpath);
          else if (rk == "polarity") {
            PROHEART_REQUIRE(rv.is_number_integer(), source, rpath, "must be -1, 0 or 1, got " << rv.dump());
            r.polarity = rv.get<int>();
          } else {
            throw InputError(source, rpath, "unknown key (expected enabled, weight, search_range_mm, polarity)");
          }
        }
      }
    } else {
      throw InputError(source, key, "unknown key of the image-force parameters");
    }
  }
  validate_image_force_params(p, source);
}

nlohmann::json image_force_params_to_json(const ImageForceParams& p) {
  nlohmann::json j = {{"smoothing_sigma_mm", p.smoothing_sigma_mm},
                      {"stiffness_kPa_per_mm", p.stiffness_kPa_per_mm},
                      {"sample_step_mm", p.sample_step_mm},
                      {"gradient_fraction", p.gradient_fraction},
                      {"min_cosine", p.min_cosine},
                      {"probe_mm", p.probe_mm},
                      {"outside_probe_mm", p.outside_probe_mm},
                      {"max_distance_mm", p.max_distance_mm},
                      {"smoothing_iterations", p.smoothing_iterations},
                      {"min_search_range_mm", p.min_search_range_mm},
                      {"shrink_evaluations", p.shrink_evaluations},
                      {"min_contrast_to_noise", p.min_contrast_to_noise},
                      {"update_interval_ms", p.update_interval_ms}};
  for (const auto& [name, r] : p.regions)
    j["regions"][name] = {{"enabled", r.enabled},
                          {"weight", r.weight},
                          {"search_range_mm", r.search_range_mm},
                          {"polarity", r.polarity}};
  return j;
}

PreparedFrame prepare_frame(const Image3<float>& image, double sigma_mm, double time_ms, const std::string& source) {
  for (std::size_t i = 0; i < image.size(); ++i)
    PROHEART_REQUIRE(std::isfinite(image[i]), source, "frame",
                     "voxel " << i << " of the frame at " << time_ms << " ms is " << image[i]
                              << ": the image forces need finite intensities");
  PreparedFrame f;
  GaussianParams gp;
  gp.sigma_mm = sigma_mm;
  f.smooth = gaussian_smooth(image, gp);
  f.grad = gradient(f.smooth);
  f.time_ms = time_ms;
  const Mat3 A = image.affine().block<3, 3>(0, 0);
  f.to_index = A.inverse();
  f.to_index_offset = -f.to_index * image.affine().block<3, 1>(0, 3);
  return f;
}

bool sample_intensity(const PreparedFrame& f, const Vec3& x, float& value) {
  return trilinear(f.smooth, to_index(f, x), value);
}

bool sample_gradient(const PreparedFrame& f, const Vec3& x, Vec3& g) {
  const Vec3 u = to_index(f, x);
  float gx, gy, gz;
  if (!trilinear(f.grad.x, u, gx) || !trilinear(f.grad.y, u, gy) || !trilinear(f.grad.z, u, gz)) return false;
  g = Vec3(gx, gy, gz);
  return true;
}

namespace {

// The edge near the gradient peak s0 on p + s n: where the intensity crosses half-way between
// its values one probe before and one probe after s0, within two samples of s0 (linear
// interpolation between sub-samples of a quarter step). The gradient of a voxel image, sampled at
// voxel centres and interpolated, peaks anywhere within a voxel of a blurred step; its
// half-level crossing is the step's position (exactly, for a symmetric blurred step, once the
// probes are centred on it: the caller applies this twice). s0 if the crossing is not found.
double refine_at_half_level(const PreparedFrame& f, const Vec3& p, const Vec3& n, double s0, const BoundaryCriteria& c) {
  float in, out;
  if (!sample_intensity(f, p + (s0 - c.probe_mm) * n, in) || !sample_intensity(f, p + (s0 + c.probe_mm) * n, out))
    return s0;
  const double level = 0.5 * (in + out);
  const double h = 0.25 * c.step_mm;
  const int M = 8;
  double best = s0, best_dist = 1e300;
  float prev = 0;
  bool have_prev = false;
  for (int m = -M; m <= M; ++m) {
    float v;
    if (!sample_intensity(f, p + (s0 + m * h) * n, v)) {
      have_prev = false;
      continue;
    }
    if (have_prev && (prev - level) * (v - level) <= 0 && prev != v) {
      const double s = s0 + (m - 1) * h + h * (level - prev) / (v - prev);
      if (std::abs(s - s0) < best_dist) {
        best_dist = std::abs(s - s0);
        best = s;
      }
    }
    prev = v;
    have_prev = true;
  }
  return best;
}

}  // namespace

BoundaryHit search_along_normal(const PreparedFrame& frame, const Vec3& p, const Vec3& n, double range_mm,
                                const BoundaryCriteria& c) {
  const int half = std::max(1, static_cast<int>(std::floor(range_mm / c.step_mm)));
  const int count = 2 * half + 1;
  // D(s) at every sample; NaN where the line leaves the image.
  std::vector<double> D(static_cast<std::size_t>(count), std::nan(""));
  std::vector<double> I(static_cast<std::size_t>(count), std::nan(""));
  std::vector<char> direction_ok(static_cast<std::size_t>(count), 0);
  for (int k = 0; k < count; ++k) {
    const double s = (k - half) * c.step_mm;
    Vec3 g;
    float v;
    if (!sample_gradient(frame, p + s * n, g) || !sample_intensity(frame, p + s * n, v)) continue;
    I[static_cast<std::size_t>(k)] = v;
    const double d = c.polarity * g.dot(n);
    D[static_cast<std::size_t>(k)] = d;
    direction_ok[static_cast<std::size_t>(k)] = d >= c.min_cosine * g.norm();
  }
  const double mid = 0.5 * (c.inside_intensity + c.outside_intensity);
  const double side = c.outside_intensity >= c.inside_intensity ? 1.0 : -1.0;  // outside above mid?
  // The region test: each probe within its region's range, from the half-way level on the near
  // side to one contrast beyond its region's intensity on the far side (so that the blood behind
  // a thin wall does not pass for the wall).
  const double contrast = std::abs(c.outside_intensity - c.inside_intensity);
  auto region_ok = [&](double s) {
    float in, out;
    if (!sample_intensity(frame, p + (s - c.probe_mm) * n, in) || !sample_intensity(frame, p + (s + c.probe_mm) * n, out))
      return false;
    return side * (in - mid) < 0 && std::abs(in - c.inside_intensity) < contrast && side * (out - mid) > 0 &&
           std::abs(out - c.outside_intensity) < contrast;
  };
  BoundaryHit best;
  for (int k = 1; k + 1 < count; ++k) {
    const auto u = static_cast<std::size_t>(k);
    const double d = D[u];
    if (!(d > c.gradient_threshold) || !direction_ok[u] || !(d > D[u - 1])) continue;  // NaN fails
    // A local maximum, possibly a plateau k..j (trilinear interpolation is linear between voxel
    // centres, so a symmetric peak between two centres is flat there): its centre.
    int j = k;
    const double tol = 1e-4 * std::abs(d);
    while (j + 1 < count && std::abs(D[static_cast<std::size_t>(j + 1)] - d) <= tol) ++j;
    if (j + 1 >= count || !(d > D[static_cast<std::size_t>(j + 1)])) continue;
    double shift = 0.5 * (j - k);
    if (j == k) {  // a single peak sample: parabolic refinement
      const double dm = D[u - 1], dp = D[u + 1], den = dm - 2 * d + dp;
      shift = den < 0 ? std::clamp(0.5 * (dm - dp) / den, -0.5, 0.5) : 0.0;
    }
    // Twice: the half level re-centred on the refined position.
    const double s0 = (k - half + shift) * c.step_mm;
    const double s = refine_at_half_level(frame, p, n, refine_at_half_level(frame, p, n, s0, c), c);
    k = j;
    if (std::abs(s) > range_mm) continue;
    if (best.found && std::abs(s) >= std::abs(best.offset_mm)) continue;
    if (!region_ok(s)) continue;
    best.found = true;
    best.offset_mm = s;
    best.strength = d;
  }
  // Else, crossings of the level half-way between the region intensities, from the myocardium's
  // side to the outside's: the boundary of a wall thinner than the blur (a 4 mm RV free wall
  // under 8 mm slices), whose edge merges with the endocardium's into one gradient peak. Only a
  // fallback: the region medians carry the blur, so the crossing is biased by a fraction of it.
  if (best.found) return best;
  for (int k = 0; k + 1 < count; ++k) {
    const auto u = static_cast<std::size_t>(k);
    const double a = I[u], b = I[u + 1];
    if (!(side * (a - mid) < 0 && side * (b - mid) >= 0)) continue;  // NaN fails
    const bool strong = (D[u] > c.gradient_threshold && direction_ok[u]) ||
                        (D[u + 1] > c.gradient_threshold && direction_ok[u + 1]);
    if (!strong) continue;
    const double s = (k - half + (mid - a) / (b - a)) * c.step_mm;
    if (std::abs(s) > range_mm || (best.found && std::abs(s) >= std::abs(best.offset_mm)) || !region_ok(s)) continue;
    best = BoundaryHit{true, s, std::max(D[u], D[u + 1])};
  }
  return best;
}

FrameBracket bracket_frames(const std::vector<double>& t, double t_ms) {
  PROHEART_ASSERT(!t.empty(), "bracket_frames without frames");
  FrameBracket b;
  if (t.size() == 1 || t_ms <= t.front()) return b;
  if (t_ms >= t.back()) {
    b.a = b.b = t.size() - 1;
    return b;
  }
  const auto it = std::upper_bound(t.begin(), t.end(), t_ms);
  b.b = static_cast<std::size_t>(it - t.begin());
  b.a = b.b - 1;
  b.w = (t_ms - t[b.a]) / (t[b.b] - t[b.a]);
  return b;
}

ForceSurface build_force_surface(const TetMesh& mesh, const std::map<std::string, Triangles>& surfaces,
                                 const ImageForceParams& p, const std::string& source) {
  ForceSurface s;
  std::vector<int> local(static_cast<std::size_t>(mesh.point_count()), -1);
  std::vector<std::set<int>> nb;
  for (std::size_t r = 0; r < kForceRegions.size(); ++r) {
    const auto& name = kForceRegions[r];
    const auto pit = p.regions.find(name);
    if (pit == p.regions.end() || !pit->second.enabled) continue;
    const auto sit = surfaces.find(name);
    if (sit == surfaces.end() || sit->second.rows() == 0) continue;
    const Triangles& T = sit->second;
    s.triangles[r] = T;
    for (Eigen::Index t = 0; t < T.rows(); ++t)
      for (int v = 0; v < 3; ++v) {
        const int id = T(t, v);
        PROHEART_REQUIRE(id >= 0 && id < mesh.point_count(), source, name,
                         "triangle " << t << " names node " << id << " outside the mesh");
        if (local[static_cast<std::size_t>(id)] < 0) {  // first region wins
          local[static_cast<std::size_t>(id)] = static_cast<int>(s.nodes.size());
          s.nodes.push_back(id);
          s.region.push_back(static_cast<int>(r));
          s.area_mm2.push_back(0);
          nb.emplace_back();
        }
      }
    for (Eigen::Index t = 0; t < T.rows(); ++t) {
      const Vec3 a = mesh.points.row(T(t, 0)), b = mesh.points.row(T(t, 1)), c = mesh.points.row(T(t, 2));
      const double area = 0.5 * (b - a).cross(c - a).norm();
      for (int v = 0; v < 3; ++v) {
        const int i = local[static_cast<std::size_t>(T(t, v))];
        if (s.region[static_cast<std::size_t>(i)] != static_cast<int>(r)) continue;
        s.area_mm2[static_cast<std::size_t>(i)] += area / 3;
        for (int w = 0; w < 3; ++w) {
          const int j = local[static_cast<std::size_t>(T(t, w))];
          if (j != i && s.region[static_cast<std::size_t>(j)] == static_cast<int>(r)) nb[static_cast<std::size_t>(i)].insert(j);
        }
      }
    }
  }
  PROHEART_REQUIRE(!s.nodes.empty(), source, "surfaces",
                   "no enabled image-force region (lv_endo, rv_endo, epi, base) among the model's tagged surfaces: "
                   "mesh the model with its anatomy (mesh-from-image tags them)");
  for (auto& n : nb) s.neighbours.emplace_back(n.begin(), n.end());
  return s;
}

Points surface_normals(const ForceSurface& s, const Points& P) {
  std::vector<int> local(static_cast<std::size_t>(P.rows()), -1);
  for (std::size_t i = 0; i < s.nodes.size(); ++i) local[static_cast<std::size_t>(s.nodes[i])] = static_cast<int>(i);
  Points N = Points::Zero(static_cast<Eigen::Index>(s.nodes.size()), 3);
  for (std::size_t r = 0; r < kForceRegions.size(); ++r) {
    const Triangles& T = s.triangles[r];
    for (Eigen::Index t = 0; t < T.rows(); ++t) {
      const Vec3 a = P.row(T(t, 0)), b = P.row(T(t, 1)), c = P.row(T(t, 2));
      const Vec3 an = (b - a).cross(c - a);  // twice the area times the unit normal
      for (int v = 0; v < 3; ++v) {
        const int i = local[static_cast<std::size_t>(T(t, v))];
        if (i >= 0 && s.region[static_cast<std::size_t>(i)] == static_cast<int>(r)) N.row(i) += an.transpose();
      }
    }
  }
  for (Eigen::Index i = 0; i < N.rows(); ++i) {
    const double len = N.row(i).norm();
    if (len > 0) N.row(i) /= len;
  }
  return N;
}

ImageForceField::ImageForceField(const TetMesh& mesh, const std::map<std::string, Triangles>& surfaces,
                                 const std::vector<Image3<float>>& frames, const std::vector<double>& times_ms,
                                 const ImageForceParams& params, const std::string& source)
    : mesh_(&mesh), p_(params), source_(source), times_(times_ms) {
  validate_image_force_params(p_, source);
  PROHEART_REQUIRE(!frames.empty(), source, "frames", "the sequence has no frame");
  PROHEART_REQUIRE(frames.size() == times_ms.size(), source, "times_ms",
                   frames.size() << " frames but " << times_ms.size() << " frame times");
  for (std::size_t f = 0; f < frames.size(); ++f) {
    PROHEART_REQUIRE(frames[f].geometry().same_grid(frames[0].geometry()), source, "frame " + std::to_string(f),
                     "the frame's size or affine differs from frame 0's: every frame must share one grid");
    PROHEART_REQUIRE(std::isfinite(times_ms[f]) && (f == 0 || times_ms[f] > times_ms[f - 1]), source, "times_ms",
                     "frame times must be finite and increasing, got " << times_ms[f] << " ms at frame " << f);
  }
  surf_ = build_force_surface(mesh, surfaces, p_, source);
  // The model must lie in the image: most surface nodes inside the grid.
  {
    const ImageGeometry& g = frames[0].geometry();
    long inside = 0;
    for (int id : surf_.nodes) {
      const Vec3 u = g.world_to_index(mesh.points.row(id).transpose());
      if ((u.array() >= -0.5).all() && (u.array() <= g.dims.cast<double>().array() - 0.5).all()) ++inside;
    }
    PROHEART_REQUIRE(inside >= 0.9 * static_cast<double>(surf_.nodes.size()), source, "affine",
                     "only " << inside << " of the model's " << surf_.nodes.size()
                             << " surface nodes lie inside the image: the model is not placed in this sequence "
                                "(both must share the world frame, e.g. a model meshed from its ED frame)");
  }
  frames_.reserve(frames.size());
  for (std::size_t f = 0; f < frames.size(); ++f)
    frames_.push_back(prepare_frame(frames[f], p_.smoothing_sigma_mm, times_ms[f], source));

  // Region intensities on the first frame at the rest positions.
  const PreparedFrame& f0 = frames_[0];
  std::vector<double> myo;
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) {
    Vec3 c = Vec3::Zero();
    for (int v = 0; v < 4; ++v) c += mesh.points.row(mesh.tets(t, v)).transpose() / 4;
    float I;
    if (sample_intensity(f0, c, I)) myo.push_back(I);
  }
  intensities_.myocardium = median(myo);
  // Per region, the wall just inside its surface (probe_mm deep) and what lies beyond it
  // (outside_probe_mm out): a thin or faint part of the wall (the RV free wall, faint in SPECT)
  // has its own intensity, which the whole myocardium's median would hide.
  const Points N0 = surface_normals(surf_, mesh.points);
  std::array<std::vector<double>, kForceRegions.size()> inside, outside;
  for (std::size_t i = 0; i < surf_.nodes.size(); ++i) {
    float I;
    const Vec3 x = mesh.points.row(surf_.nodes[i]).transpose(), n = N0.row(static_cast<Eigen::Index>(i)).transpose();
    const auto r = static_cast<std::size_t>(surf_.region[i]);
    if (sample_intensity(f0, x + p_.outside_probe_mm * n, I)) outside[r].push_back(I);
    if (sample_intensity(f0, x - p_.probe_mm * n, I)) inside[r].push_back(I);
  }
  const double sigma_edge = std::max(p_.smoothing_sigma_mm, 0.5);
  for (std::size_t r = 0; r < kForceRegions.size(); ++r) {
    if (surf_.triangles[r].rows() == 0) continue;
    const std::string& name = kForceRegions[r];
    const RegionForceParams& rp = p_.regions.at(name);
    BoundaryCriteria& c = criteria_[r];
    c.inside_intensity = median(inside[r]);
    c.outside_intensity = median(outside[r]);
    const double contrast = std::abs(c.outside_intensity - c.inside_intensity);
    const double spread = 0.5 * (robust_sigma(inside[r]) + robust_sigma(outside[r]));
    c.usable = contrast >= p_.min_contrast_to_noise * spread && contrast > 0;
    intensities_.contrast_to_noise[name] = spread > 0 ? contrast / spread : (contrast > 0 ? 1e300 : 0.0);
    if (!c.usable)
      PROHEART_WARN("image forces: region " << name << " has no usable contrast on the first frame (wall "
                                            << c.inside_intensity << ", outside " << c.outside_intensity
                                            << ", spread " << spread << "): no force there");
    c.polarity = rp.polarity != 0 ? rp.polarity : (c.outside_intensity >= c.inside_intensity ? 1 : -1);
    c.gradient_threshold = p_.gradient_fraction * contrast / (std::sqrt(2 * std::numbers::pi) * sigma_edge);
    c.min_cosine = p_.min_cosine;
    c.probe_mm = p_.probe_mm;
    c.step_mm = p_.sample_step_mm;
    intensities_.outside[name] = c.outside_intensity;
    intensities_.inside[name] = c.inside_intensity;
    intensities_.polarity[name] = c.polarity;
    intensities_.gradient_threshold[name] = c.gradient_threshold;
  }
  stiffness_ = Eigen::VectorXd::Zero(mesh.point_count());
  for (std::size_t i = 0; i < surf_.nodes.size(); ++i)
    stiffness_[surf_.nodes[i]] = p_.regions.at(kForceRegions[static_cast<std::size_t>(surf_.region[i])]).weight *
                                 p_.stiffness_kPa_per_mm * surf_.area_mm2[i];
}

FrameTargets ImageForceField::targets(std::size_t f, const Points& P, double scale) const {
  PROHEART_ASSERT(f < frames_.size(), "frame index out of range");
  const std::size_t n = surf_.nodes.size();
  const Points N = surface_normals(surf_, P);
  FrameTargets T;
  T.to_target = Points::Zero(static_cast<Eigen::Index>(n), 3);
  T.confidence.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = static_cast<std::size_t>(surf_.region[i]);
    const double range = std::max(p_.regions.at(kForceRegions[r]).search_range_mm * scale, p_.sample_step_mm);
    const Vec3 x = P.row(surf_.nodes[i]).transpose(), nrm = N.row(static_cast<Eigen::Index>(i)).transpose();
    if (nrm.squaredNorm() == 0 || !criteria_[r].usable) continue;
    const BoundaryHit h = search_along_normal(frames_[f], x, nrm, range, criteria_[r]);
    if (!h.found || std::abs(h.offset_mm) > p_.max_distance_mm) continue;
    T.to_target.row(static_cast<Eigen::Index>(i)) = h.offset_mm * nrm.transpose();
    T.confidence[i] = 1.0;
    ++T.found;
  }
  // Smoothing over the neighbours: confidence-weighted means of the displacements to target.
  for (int it = 0; it < p_.smoothing_iterations; ++it) {
    Points D = Points::Zero(static_cast<Eigen::Index>(n), 3);
    std::vector<double> C(n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      double wsum = T.confidence[i];
      Vec3 d = T.confidence[i] * T.to_target.row(static_cast<Eigen::Index>(i)).transpose();
      for (int j : surf_.neighbours[i]) {
        wsum += T.confidence[static_cast<std::size_t>(j)];
        d += T.confidence[static_cast<std::size_t>(j)] * T.to_target.row(j).transpose();
      }
      C[i] = wsum / static_cast<double>(1 + surf_.neighbours[i].size());
      if (wsum > 0) D.row(static_cast<Eigen::Index>(i)) = (d / wsum).transpose();
    }
    T.to_target = D;
    T.confidence = C;
  }
  return T;
}

double ImageForceField::current_range_scale() const {
  // R_k = R_min + (R - R_min) exp(-k / tau), as a scale of each region's R (R_min capped at R).
  const double e = std::exp(-static_cast<double>(evaluations_) / p_.shrink_evaluations);
  double rmax = 0;
  for (const auto& [name, r] : p_.regions)
    if (r.enabled) rmax = std::max(rmax, r.search_range_mm);
  const double rmin_frac = rmax > 0 ? std::min(1.0, p_.min_search_range_mm / rmax) : 1.0;
  return rmin_frac + (1 - rmin_frac) * e;
}

Eigen::VectorXd ImageForceField::load(double t_ms, const Eigen::VectorXd& U) {
  const std::size_t n = surf_.nodes.size();
  if (evaluations_ == 0 || t_ms - last_search_ms_ >= p_.update_interval_ms - 1e-9 || t_ms < last_search_ms_) {
    // New targets: on the two frames around t, from the current positions, blended in time.
    const Points P = mesh_->points + U.reshaped<Eigen::RowMajor>(mesh_->point_count(), 3);
    const FrameBracket b = bracket_frames(times_, t_ms);
    const double scale = current_range_scale();
    ++evaluations_;
    const FrameTargets A = targets(b.a, P, scale);
    const FrameTargets B = b.b == b.a || b.w == 0 ? A : targets(b.b, P, scale);
    pull_ = Points::Zero(static_cast<Eigen::Index>(n), 3);
    confidence_.assign(n, 0.0);
    double csum = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      const int id = surf_.nodes[i];
      const double ca = (1 - b.w) * A.confidence[i], cb = b.w * B.confidence[i];
      confidence_[i] = ca + cb;
      csum += ca + cb;
      for (int d = 0; d < 3; ++d)  // c_a (y_a - X) + c_b (y_b - X), y = X + U + to_target
        pull_(ii, d) = ca * (U[3 * id + d] + A.to_target(ii, d)) + cb * (U[3 * id + d] + B.to_target(ii, d));
    }
    last_confidence_ = n ? csum / static_cast<double>(n) : 0;
    last_search_ms_ = t_ms;
  }
  // k (c_a y_a + c_b y_b - c X) + k (1 - c) U: springs toward the (last found) targets.
  Eigen::VectorXd F = Eigen::VectorXd::Zero(3 * mesh_->point_count());
  for (std::size_t i = 0; i < n; ++i) {
    const int id = surf_.nodes[i];
    const double k = stiffness_[id], c = confidence_[i];
    for (int d = 0; d < 3; ++d) F[3 * id + d] = k * (pull_(static_cast<Eigen::Index>(i), d) + (1 - c) * U[3 * id + d]);
  }
  return F;
}

void ImageForceField::restore(const ImageForceState& s) {
  const auto n = static_cast<Eigen::Index>(surf_.nodes.size());
  PROHEART_REQUIRE(s.evaluations >= 0 && (s.evaluations == 0 || (s.pull.rows() == n && s.confidence.size() == surf_.nodes.size())),
                   source_, "checkpoint", "the image-force state does not fit this model");
  evaluations_ = s.evaluations;
  last_confidence_ = s.last_confidence;
  last_search_ms_ = s.last_search_ms;
  pull_ = s.pull;
  confidence_ = s.confidence;
}

nlohmann::json ImageForceField::describe() const {
  nlohmann::json j = image_force_params_to_json(p_);
  j["frames"] = frames_.size();
  j["myocardium_intensity"] = intensities_.myocardium;
  for (std::size_t r = 0; r < kForceRegions.size(); ++r) {
    const std::string& name = kForceRegions[r];
    long count = 0;
    for (int g : surf_.region) count += g == static_cast<int>(r);
    if (count == 0) continue;
    j["regions"][name]["nodes"] = count;
    j["regions"][name]["outside_intensity"] = intensities_.outside.at(name);
    j["regions"][name]["inside_intensity"] = intensities_.inside.at(name);
    j["regions"][name]["polarity_used"] = intensities_.polarity.at(name);
    j["regions"][name]["gradient_threshold_per_mm"] = intensities_.gradient_threshold.at(name);
    j["regions"][name]["contrast_to_noise"] = intensities_.contrast_to_noise.at(name);
    j["regions"][name]["usable"] = criteria_[r].usable;
  }
  return j;
}

}  // namespace proheart
