#include "phantom/phantom_comparison.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "analysis/cavity_volume.h"
#include "core/error.h"
#include "phantom/phantom_surfaces.h"

namespace proheart {
namespace {

// The triangles F of the points P as a compact mesh (only the vertices F uses).
TriMesh compact(const Points& P, const Triangles& F) {
  std::vector<int> map(static_cast<std::size_t>(P.rows()), -1);
  int n = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      int& m = map[static_cast<std::size_t>(F(f, c))];
      if (m < 0) m = n++;
    }
  TriMesh out;
  out.V.resize(n, 3);
  for (Eigen::Index v = 0; v < P.rows(); ++v)
    if (map[static_cast<std::size_t>(v)] >= 0) out.V.row(map[static_cast<std::size_t>(v)]) = P.row(v);
  out.F.resize(F.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) out.F(f, c) = map[static_cast<std::size_t>(F(f, c))];
  return out;
}

const TriMesh* true_surface(const PhantomSurfaces& s, const std::string& name) {
  if (name == "lv_endo") return &s.lv_endo;
  if (name == "rv_endo") return &s.rv_endo;
  if (name == "epi") return &s.epi;
  return nullptr;
}

nlohmann::json stats_json(const SurfaceDistanceStats& d) {
  return {{"mean_mm", d.mean_mm},
          {"p95_mm", d.p95_mm},
          {"hausdorff_mm", d.hausdorff_mm},
          {"model_to_truth", {{"mean_mm", d.mean_a_to_b_mm}, {"p95_mm", d.p95_a_to_b_mm}, {"max_mm", d.max_a_to_b_mm}}},
          {"truth_to_model", {{"mean_mm", d.mean_b_to_a_mm}, {"p95_mm", d.p95_b_to_a_mm}, {"max_mm", d.max_b_to_a_mm}}}};
}

nlohmann::json frame_json(const PhantomFrameError& f) {
  nlohmann::json j = {{"frame", f.frame},
                      {"time_ms", f.time_ms},
                      {"lv_dice", f.lv_dice},
                      {"lv_volume_model_ml", f.lv_volume_model_ml},
                      {"lv_volume_truth_ml", f.lv_volume_truth_ml},
                      {"lv_volume_error_ml", f.lv_volume_error_ml},
                      {"lv_volume_error_percent", f.lv_volume_error_percent},
                      {"lv_overlap_grid",
                       {{"model_ml", f.lv_overlap.volume_a_mm3 / 1000},
                        {"truth_ml", f.lv_overlap.volume_b_mm3 / 1000},
                        {"intersection_ml", f.lv_overlap.intersection_mm3 / 1000},
                        {"jaccard", f.lv_overlap.jaccard},
                        {"open_columns", f.lv_overlap.open_columns}}}};
  for (const auto& s : f.surfaces) j[s.surface] = stats_json(s.d);
  return j;
}

}  // namespace

const SurfaceFrameError* PhantomFrameError::find(const std::string& surface) const {
  for (const auto& s : surfaces)
    if (s.surface == surface) return &s;
  return nullptr;
}

Phantom phantom_from_truth(const nlohmann::json& truth, const std::string& file) {
  PROHEART_REQUIRE(truth.is_object() && truth.contains("parameters"), file, "parameters",
                   "missing: the phantom's parameters (make-phantom writes them into truth.json) are needed to "
                   "rebuild its exact surfaces at the frame times");
  const Phantom ph(phantom_params_from_json(truth["parameters"], file), file);
  // The parameters must be those that made this truth (a hand-edited or mixed-up file).
  if (truth.contains("summary") && truth["summary"].is_object()) {
    const auto& s = truth["summary"];
    auto check = [&](const char* key, double rebuilt) {
      if (!s.contains(key)) return;
      PROHEART_REQUIRE(s[key].is_number(), file, std::string("summary/") + key, "expected a number");
      const double v = s[key].get<double>();
      PROHEART_REQUIRE(std::abs(v - rebuilt) <= 1e-6 * std::max(1.0, std::abs(rebuilt)), file,
                       std::string("summary/") + key,
                       "is " << v << " but the phantom of its \"parameters\" gives " << rebuilt
                             << ": the parameters are not those of this truth");
    };
    check("lv_edv_ml", ph.lv_edv_ml());
    check("lv_ef", ph.lv_ef());
    check("period_ms", ph.period_ms());
  }
  return ph;
}

PhantomFrameComparison compare_with_phantom_frames(const HeartMotion& m, const Phantom& ph,
                                                   const PhantomComparisonParams& p) {
  for (auto [name, v] : {std::pair{"truth_edge_mm", p.truth_edge_mm}, {"sample_spacing_mm", p.sample_spacing_mm},
                         {"dice_grid_mm", p.dice_grid_mm}})
    PROHEART_REQUIRE(v > 0 && std::isfinite(v), "", name, "must be > 0 mm, got " << v);
  PROHEART_REQUIRE(m.displacements.size() == m.times_ms.size(), m.series_file, "times_ms",
                   m.times_ms.size() << " times for " << m.displacements.size() << " displacement frames");
  const double period = ph.period_ms();
  for (std::size_t k = 0; k < m.times_ms.size(); ++k) {
    const double t = m.times_ms[k];
    // 1 us of slack, as the truth frames are matched (a NIfTI stores the frame interval in float32).
    PROHEART_REQUIRE(std::isfinite(t) && t >= -1e-3 && t <= period + 1e-3, m.series_file, "times_ms",
                     "frame " << k << " at " << t << " ms lies outside the truth's cycle [0, " << period << "] ms");
  }
  const auto lv = m.surfaces.find("lv_endo");
  PROHEART_REQUIRE(lv != m.surfaces.end() && lv->second.rows() > 0, m.model_file, "surfaces/lv_endo",
                   "the model has no LV endocardium to compare");
  CavityTopology lv_topo;
  try {
    lv_topo = cavity_topology(lv->second, "lv_endo");
  } catch (const InputError& e) {
    throw InputError(m.model_file, "surfaces/lv_endo", e.what());
  }
  PROHEART_REQUIRE(!lv_topo.loops.empty(), m.model_file, "surfaces/lv_endo",
                   "a closed surface: no base loop to close the cavity by");

  PhantomFrameComparison out;
  out.params = p;
  for (const char* s : {"lv_endo", "rv_endo", "epi"}) {
    const auto it = m.surfaces.find(s);
    if (it == m.surfaces.end() || it->second.rows() == 0) continue;
    if (std::string(s) == "rv_endo" && ph.params().lv_only) out.skipped.emplace_back(s);
    else out.surfaces.emplace_back(s);
  }
  PhantomMeshParams mp;
  mp.edge_mm = p.truth_edge_mm;
  for (std::size_t k = 0; k < m.times_ms.size(); ++k) {
    const double t = std::clamp(m.times_ms[k], 0.0, period);
    const Points& U = m.displacements[k];
    PROHEART_REQUIRE(U.rows() == m.mesh.points.rows(), m.series_file, "displacement",
                     "frame " << k << " has " << U.rows() << " nodes, the model " << m.mesh.points.rows());
    const Points P = m.mesh.points + U;
    const PhantomSurfaces truth = phantom_surfaces(ph, t, mp);
    PhantomFrameError f;
    f.frame = static_cast<int>(k);
    f.time_ms = m.times_ms[k];
    for (const auto& s : out.surfaces)
      f.surfaces.push_back({s, surface_distance_stats(compact(P, m.surfaces.at(s)), *true_surface(truth, s),
                                                      p.sample_spacing_mm)});
    f.lv_overlap = closed_surface_overlap(closed_cavity(P, lv_topo), phantom_cavity_surface(truth, false), p.dice_grid_mm);
    f.lv_dice = f.lv_overlap.dice;
    f.lv_volume_model_ml = cavity_volume(P, lv_topo) / 1000;
    f.lv_volume_truth_ml = ph.lv_volume_ml(t);
    f.lv_volume_error_ml = f.lv_volume_model_ml - f.lv_volume_truth_ml;
    f.lv_volume_error_percent = 100 * f.lv_volume_error_ml / f.lv_volume_truth_ml;
    out.frames.push_back(std::move(f));
  }
  for (std::size_t k = 0; k < out.frames.size(); ++k) {
    if (out.frames[k].lv_volume_truth_ml > out.frames[static_cast<std::size_t>(out.ed_frame)].lv_volume_truth_ml)
      out.ed_frame = static_cast<int>(k);
    if (out.frames[k].lv_volume_truth_ml < out.frames[static_cast<std::size_t>(out.es_frame)].lv_volume_truth_ml)
      out.es_frame = static_cast<int>(k);
  }
  return out;
}

nlohmann::json to_json(const PhantomFrameComparison& c) {
  nlohmann::json frames = nlohmann::json::array();
  for (const auto& f : c.frames) frames.push_back(frame_json(f));
  nlohmann::json j = {
      {"params",
       {{"truth_edge_mm", c.params.truth_edge_mm},
        {"sample_spacing_mm", c.params.sample_spacing_mm},
        {"dice_grid_mm", c.params.dice_grid_mm}}},
      {"surfaces", c.surfaces},
      {"skipped_surfaces", c.skipped},
      {"ed_frame", c.ed_frame},
      {"es_frame", c.es_frame},
      {"conventions",
       {{"distance", "mm; per surface, the model's surface moved by the frame's displacement against the phantom's "
                     "exact surface at the frame time; mean = average of the two directed area-weighted means, "
                     "p95 = larger directed 95th percentile, hausdorff = larger directed maximum (sampled)"},
        {"lv_dice", "2|A n B| / (|A| + |B|), A the model's LV cavity closed by a fan cap over its base loop, B the "
                    "phantom's exact LV cavity closed by its base-plane disc, on columns of dice_grid_mm (exact "
                    "along world z)"},
        {"lv_volume", "mL; model: the closed cavity's volume (divergence theorem), truth: the phantom's analytic "
                      "(1 - EF f(t)) V(0); error = model - truth"},
        {"ed_es", "the truth's ED / ES frame: largest / smallest true LV volume over the frames"}}},
      {"frames", frames}};
  if (!c.frames.empty()) {
    j["ed"] = frame_json(c.frames[static_cast<std::size_t>(c.ed_frame)]);
    j["es"] = frame_json(c.frames[static_cast<std::size_t>(c.es_frame)]);
  }
  return j;
}

}  // namespace proheart
