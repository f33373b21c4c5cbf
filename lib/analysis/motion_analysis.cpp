#include "analysis/motion_analysis.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "analysis/cavity_volume.h"
#include "analysis/strain.h"
#include "analysis/surface_distance.h"
#include "core/error.h"
#include "core/log.h"

namespace proheart {
namespace {

std::vector<int> vertices_of(const Triangles& F) {
  std::set<int> s;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) s.insert(F(f, k));
  return {s.begin(), s.end()};
}

Peak find_peak(const std::vector<double>& v, const std::vector<double>& t, int ed, double offset = 0) {
  Peak p;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) continue;
    if (p.frame < 0 || std::abs(v[i] - offset) > std::abs(p.value)) {
      p.value = v[i] - offset;
      p.frame = static_cast<int>(i);
    }
  }
  if (p.frame >= 0) {
    p.time_ms = t[static_cast<std::size_t>(p.frame)];
    p.time_to_peak_ms = p.time_ms - t[static_cast<std::size_t>(ed)];
  }
  return p;
}

double mean_or_nan(double sum, double weight) {
  return weight > 0 ? sum / weight : std::numeric_limits<double>::quiet_NaN();
}

void validate(const HeartMotion& m, const MotionAnalysisParams& p) {
  const auto N = m.mesh.points.rows();
  PROHEART_REQUIRE(N > 0, m.model_file, "points", "the model has no points");
  PROHEART_REQUIRE(m.times_ms.size() == m.displacements.size(), m.series_file, "times_ms",
                   m.times_ms.size() << " times for " << m.displacements.size() << " displacement frames");
  PROHEART_REQUIRE(m.displacements.size() >= 2, m.series_file, "displacement",
                   "a single frame (" << m.displacements.size()
                                      << "): cardiac function needs at least 2 frames");
  for (std::size_t k = 0; k < m.displacements.size(); ++k) {
    PROHEART_REQUIRE(m.displacements[k].rows() == N, m.series_file, "displacement[" + std::to_string(k) + "]",
                     "has " << m.displacements[k].rows() << " nodes, the model has " << N);
    PROHEART_REQUIRE(m.displacements[k].allFinite(), m.series_file, "displacement[" + std::to_string(k) + "]",
                     "non-finite displacement values");
    PROHEART_REQUIRE(std::isfinite(m.times_ms[k]), m.series_file, "times_ms", "non-finite time");
    if (k > 0)
      PROHEART_REQUIRE(m.times_ms[k] > m.times_ms[k - 1], m.series_file, "times_ms",
                       "times must increase strictly (frame " << k << ": " << m.times_ms[k]
                                                               << " ms after " << m.times_ms[k - 1] << " ms)");
  }
  PROHEART_REQUIRE(m.surfaces.count("lv_endo") && m.surfaces.at("lv_endo").rows() > 0, m.model_file,
                   "surfaces/lv_endo", "the model has no LV endocardium surface (tag \"lv_endo\")");
  for (const auto& [name, F] : m.surfaces)
    if (F.rows() > 0)
      PROHEART_REQUIRE(F.minCoeff() >= 0 && F.maxCoeff() < N, m.model_file, "surfaces/" + name,
                       "vertex index out of range [0, " << N << ")");
  if (!m.aha.empty())
    PROHEART_REQUIRE(static_cast<Eigen::Index>(m.aha.size()) == m.mesh.tets.rows(), m.model_file, "aha",
                     m.aha.size() << " AHA labels for " << m.mesh.tets.rows() << " tets");
  PROHEART_REQUIRE(0 < p.level_bounds[0] && p.level_bounds[0] < p.level_bounds[1] && p.level_bounds[1] < 1,
                   "", "level_bounds", "expected 0 < base/equator < equator/apex < 1");
  PROHEART_REQUIRE(p.min_radius_fraction >= 0 && p.min_radius_fraction < 1, "", "min_radius_fraction",
                   "expected in [0, 1)");
}

// Wraps an InputError from a surface/volume helper with the model file name.
template <class F>
auto with_file(const std::string& file, const std::string& field, F&& f) {
  try {
    return f();
  } catch (const InputError& e) {
    throw InputError(file, field, e.what());
  }
}

}  // namespace

MotionAnalysis analyse_motion(const HeartMotion& m, const MotionAnalysisParams& p) {
  validate(m, p);
  const std::size_t T = m.displacements.size();
  const Points& X = m.mesh.points;
  std::vector<Points> x(T);
  for (std::size_t k = 0; k < T; ++k) x[k] = X + m.displacements[k];

  MotionAnalysis a;
  a.times_ms = m.times_ms;
  a.level_bounds = p.level_bounds;

  // 1. Volumes, ED and ES.
  const CavityTopology lv = with_file(m.model_file, "surfaces/lv_endo",
                                      [&] { return cavity_topology(m.surfaces.at("lv_endo"), "lv_endo"); });
  PROHEART_REQUIRE(!lv.loops.empty(), m.model_file, "surfaces/lv_endo",
                   "the LV endocardium is closed: expected it open at the base");
  for (std::size_t k = 0; k < T; ++k) a.lv_volume_mm3.push_back(cavity_volume(x[k], lv));
  for (std::size_t k = 0; k < T; ++k)
    PROHEART_REQUIRE(a.lv_volume_mm3[k] > 0, m.model_file, "surfaces/lv_endo",
                     "frame " << k << ": LV cavity volume " << a.lv_volume_mm3[k]
                              << " mm^3; expected > 0 (is the endocardium oriented out of the myocardium?)");
  a.lv = ejection_summary(a.lv_volume_mm3);
  a.ed_frame = a.lv.ed_frame;
  a.es_frame = a.lv.es_frame;
  if (m.surfaces.count("rv_endo") && m.surfaces.at("rv_endo").rows() > 0) {
    const CavityTopology rv = with_file(m.model_file, "surfaces/rv_endo",
                                        [&] { return cavity_topology(m.surfaces.at("rv_endo"), "rv_endo"); });
    if (rv.loops.empty()) {
      a.notes.push_back("rv_endo is closed (no boundary loop): RV volume from the surface as it is");
    }
    for (std::size_t k = 0; k < T; ++k) a.rv_volume_mm3.push_back(cavity_volume(x[k], rv));
    PROHEART_REQUIRE(a.rv_volume_mm3[0] > 0, m.model_file, "surfaces/rv_endo",
                     "RV cavity volume " << a.rv_volume_mm3[0]
                                         << " mm^3; expected > 0 (is the endocardium oriented out of the myocardium?)");
    a.rv = with_file(m.series_file, "rv_volume", [&] { return ejection_summary(a.rv_volume_mm3); });
  } else {
    a.notes.push_back("no rv_endo surface: RV volume not computed");
  }
  const std::size_t ed = static_cast<std::size_t>(a.ed_frame);
  const Points& xe = x[ed];

  // 2. Long axis at ED.
  a.axis = with_file(m.model_file, "surfaces/lv_endo", [&] { return lv_long_axis(xe, lv); });
  const LongAxis& ax = a.axis;
  const double rmin = p.min_radius_fraction * ax.length_mm;

  // 3. Rotation and radial contraction per level, per point set.
  std::vector<std::pair<std::string, std::vector<int>>> sets;
  for (const char* s : {"lv_endo", "rv_endo", "epi"})
    if (m.surfaces.count(s) && m.surfaces.at(s).rows() > 0) sets.emplace_back(s, vertices_of(m.surfaces.at(s)));
  {
    std::vector<int> nodes;
    if (!m.aha.empty()) {
      std::set<int> s;
      for (Eigen::Index t = 0; t < m.mesh.tets.rows(); ++t)
        if (m.aha[static_cast<std::size_t>(t)] > 0)
          for (int k = 0; k < 4; ++k) s.insert(m.mesh.tets(t, k));
      nodes.assign(s.begin(), s.end());
    }
    if (nodes.empty()) {
      nodes.resize(static_cast<std::size_t>(X.rows()));
      for (Eigen::Index i = 0; i < X.rows(); ++i) nodes[static_cast<std::size_t>(i)] = static_cast<int>(i);
      a.notes.push_back("myocardium = all mesh nodes (no AHA labels to select the LV wall)");
    }
    sets.emplace_back("myocardium", std::move(nodes));
  }
  for (const auto& [name, nodes] : sets) {
    LevelCurves lc;
    lc.name = name;
    std::array<std::vector<int>, 3> members;
    for (int i : nodes) {
      const Vec3 pe = xe.row(i).transpose();
      if (ax.radius(pe) < rmin || ax.radius(pe) == 0) continue;
      members[static_cast<std::size_t>(level_of(ax.axial(pe), p.level_bounds))].push_back(i);
    }
    for (int l = 0; l < 3; ++l) {
      const auto& mem = members[static_cast<std::size_t>(l)];
      lc.point_count[static_cast<std::size_t>(l)] = static_cast<int>(mem.size());
      double sax = 0;
      for (int i : mem) sax += ax.axial(xe.row(i).transpose()) * ax.length_mm;
      lc.mean_axial_mm[static_cast<std::size_t>(l)] = mean_or_nan(sax, static_cast<double>(mem.size()));
      for (std::size_t k = 0; k < T; ++k) {
        double rot = 0, rad = 0;
        for (int i : mem) {
          const Vec3 pe = xe.row(i).transpose(), pk = x[k].row(i).transpose();
          rot += rotation_about_axis_deg(ax, pe, pk);
          const double r0 = ax.radius(pe);
          rad += 100.0 * (r0 - ax.radius(pk)) / r0;
        }
        const double n = static_cast<double>(mem.size());
        lc.rotation_deg[static_cast<std::size_t>(l)].push_back(mean_or_nan(rot, n));
        lc.radial_pct[static_cast<std::size_t>(l)].push_back(mean_or_nan(rad, n));
      }
    }
    for (std::size_t k = 0; k < T; ++k) {
      const double tw = lc.rotation_deg[2][k] - lc.rotation_deg[0][k];
      lc.twist_deg.push_back(tw);
      lc.torsion_deg_per_mm.push_back(tw / ax.length_mm);
    }
    lc.peak_twist = find_peak(lc.twist_deg, a.times_ms, a.ed_frame);
    a.levels.push_back(std::move(lc));
  }
  a.twist_surface = a.level_curves(p.twist_surface) ? p.twist_surface : "lv_endo";
  if (a.twist_surface != p.twist_surface)
    a.notes.push_back("no " + p.twist_surface + " surface: headline twist from lv_endo");
  a.radial_surface = a.level_curves(p.radial_surface) ? p.radial_surface : "lv_endo";

  // Per-vertex AHA label: the most frequent non-zero label of the incident tets.
  std::vector<int> vertex_aha;
  if (!m.aha.empty()) {
    std::vector<std::array<int, 18>> votes(static_cast<std::size_t>(X.rows()));
    for (auto& v : votes) v.fill(0);
    for (Eigen::Index t = 0; t < m.mesh.tets.rows(); ++t) {
      const int s = m.aha[static_cast<std::size_t>(t)];
      PROHEART_REQUIRE(s >= 0 && s <= 17, m.model_file, "aha", "tet " << t << ": label " << s << ", expected 0..17");
      if (s > 0)
        for (int k = 0; k < 4; ++k) ++votes[static_cast<std::size_t>(m.mesh.tets(t, k))][static_cast<std::size_t>(s)];
    }
    vertex_aha.assign(static_cast<std::size_t>(X.rows()), 0);
    for (std::size_t i = 0; i < votes.size(); ++i) {
      int best = 0;
      for (int s = 1; s <= 17; ++s)
        if (votes[i][static_cast<std::size_t>(s)] > votes[i][static_cast<std::size_t>(best)]) best = s;
      vertex_aha[i] = votes[i][static_cast<std::size_t>(best)] > 0 ? best : 0;
    }
    if (std::all_of(vertex_aha.begin(), vertex_aha.end(), [](int s) { return s == 0; })) vertex_aha.clear();
  }

  // 4. Wall thickness: from the outer wall (epi, and the RV side of the septum) to lv_endo.
  if (p.thickness && m.surfaces.count("epi") && m.surfaces.at("epi").rows() > 0) {
    std::set<int> endo_v;
    for (int v : vertices_of(m.surfaces.at("lv_endo"))) endo_v.insert(v);
    std::vector<int> outer;
    std::vector<int> group_of;  // group index per outer vertex
    std::vector<std::string> names;
    a.thickness_by_aha = !vertex_aha.empty();
    if (a.thickness_by_aha) {
      std::set<int> cand;
      for (const char* s : {"epi", "rv_endo"})
        if (m.surfaces.count(s))
          for (int v : vertices_of(m.surfaces.at(s))) cand.insert(v);
      for (int s = 1; s <= 17; ++s) names.push_back(std::to_string(s));
      for (int v : cand)
        if (!endo_v.count(v) && vertex_aha[static_cast<std::size_t>(v)] > 0) {
          outer.push_back(v);
          group_of.push_back(vertex_aha[static_cast<std::size_t>(v)] - 1);
        }
    } else {
      a.notes.push_back("no AHA labels: wall thickness per level (base, equator, apex) from epi vertices only"
                        " (in a biventricular model this includes the RV free wall)");
      for (const auto& n : level_names()) names.push_back(n);
      for (int v : vertices_of(m.surfaces.at("epi"))) {
        if (endo_v.count(v)) continue;
        const double xi = ax.axial(xe.row(v).transpose());
        if (xi < 0) continue;  // above the base plane
        outer.push_back(v);
        group_of.push_back(level_of(xi, p.level_bounds));
      }
    }
    const std::size_t G = names.size();
    std::vector<GroupCurve> curves(G);
    for (std::size_t g = 0; g < G; ++g) curves[g].group = names[g];
    for (int g : group_of) ++curves[static_cast<std::size_t>(g)].count;
    const Triangles& endo = m.surfaces.at("lv_endo");
    for (std::size_t k = 0; k < T; ++k) {
      const std::vector<double> d = distances_to_surface(x[k], outer, endo);
      std::vector<double> sum(G, 0.0);
      for (std::size_t i = 0; i < outer.size(); ++i) sum[static_cast<std::size_t>(group_of[i])] += d[i];
      for (std::size_t g = 0; g < G; ++g) curves[g].values.push_back(mean_or_nan(sum[g], curves[g].count));
    }
    for (auto& c : curves) {
      if (c.count == 0) continue;
      c.peak = find_peak(c.values, a.times_ms, a.ed_frame, c.values[ed]);
      a.thickness_mm.push_back(std::move(c));
    }
  } else if (p.thickness) {
    a.notes.push_back("no epi surface: wall thickness not computed");
  }

  // 5. Strain per tet from ED, projected on the local cylindrical frame.
  if (p.strain && m.mesh.tets.rows() > 0) {
    const auto M = m.mesh.tets.rows();
    PROHEART_REQUIRE(m.mesh.tets.minCoeff() >= 0 && m.mesh.tets.maxCoeff() < X.rows(), m.model_file, "tets",
                     "vertex index out of range");
    std::vector<int> tets;
    for (Eigen::Index t = 0; t < M; ++t)
      if (m.aha.empty() || m.aha[static_cast<std::size_t>(t)] > 0) tets.push_back(static_cast<int>(t));
    if (tets.size() == 0) {
      for (Eigen::Index t = 0; t < M; ++t) tets.push_back(static_cast<int>(t));
    }
    if (m.aha.empty()) a.notes.push_back("no AHA labels: global strain over all tets, no per-segment strain");
    std::vector<std::array<Vec3, 3>> dirs(tets.size());
    std::vector<double> w(tets.size());
    std::vector<Mat3> Dm_inv(tets.size());
    std::vector<bool> off_axis(tets.size());
    for (std::size_t j = 0; j < tets.size(); ++j) {
      const auto t = tets[j];
      Vec3 c = Vec3::Zero();
      for (int k = 0; k < 4; ++k) c += xe.row(m.mesh.tets(t, k)).transpose() / 4.0;
      const Vec3 r = ax.radial(c);
      dirs[j] = {r, ax.direction.cross(r), ax.direction};
      off_axis[j] = ax.radius(c) >= rmin && ax.radius(c) > 0;
      Mat3 Dm;
      const Vec3 p0 = xe.row(m.mesh.tets(t, 0)).transpose();
      for (int k = 0; k < 3; ++k) Dm.col(k) = xe.row(m.mesh.tets(t, k + 1)).transpose() - p0;
      w[j] = std::abs(Dm.determinant()) / 6.0;
      PROHEART_REQUIRE(w[j] > 0, m.model_file, "tets", "tet " << t << " is flat at end-diastole");
      Dm_inv[j] = Dm.inverse();
    }
    std::vector<std::string> names{"global"};
    std::vector<int> group_of(tets.size(), 0);
    if (!m.aha.empty()) {
      for (int s = 1; s <= 17; ++s) names.push_back(std::to_string(s));
      for (std::size_t j = 0; j < tets.size(); ++j) group_of[j] = std::max(0, m.aha[static_cast<std::size_t>(tets[j])]);
    }
    const std::size_t G = names.size();
    for (int c = 0; c < 3; ++c) {
      a.strain[static_cast<std::size_t>(c)].resize(G);
      for (std::size_t g = 0; g < G; ++g) a.strain[static_cast<std::size_t>(c)][g].group = names[g];
    }
    std::vector<std::array<double, 3>> wsum(G, {0, 0, 0});
    for (std::size_t j = 0; j < tets.size(); ++j)
      for (int c = 0; c < 3; ++c) {
        const bool use = c == 2 || off_axis[j];
        if (!use) continue;
        wsum[0][static_cast<std::size_t>(c)] += w[j];
        ++a.strain[static_cast<std::size_t>(c)][0].count;
        if (group_of[j] > 0) {
          wsum[static_cast<std::size_t>(group_of[j])][static_cast<std::size_t>(c)] += w[j];
          ++a.strain[static_cast<std::size_t>(c)][static_cast<std::size_t>(group_of[j])].count;
        }
      }
    for (std::size_t k = 0; k < T; ++k) {
      std::vector<std::array<double, 3>> sum(G, {0, 0, 0});
      for (std::size_t j = 0; j < tets.size(); ++j) {
        const auto t = tets[j];
        Mat3 Ds;
        const Vec3 p0 = x[k].row(m.mesh.tets(t, 0)).transpose();
        for (int q = 0; q < 3; ++q) Ds.col(q) = x[k].row(m.mesh.tets(t, q + 1)).transpose() - p0;
        const Mat3 E = green_lagrange(Ds * Dm_inv[j]);
        for (int c = 0; c < 3; ++c) {
          if (c != 2 && !off_axis[j]) continue;
          const double e = normal_strain(E, dirs[j][static_cast<std::size_t>(c)]);
          sum[0][static_cast<std::size_t>(c)] += w[j] * e;
          if (group_of[j] > 0) sum[static_cast<std::size_t>(group_of[j])][static_cast<std::size_t>(c)] += w[j] * e;
        }
      }
      for (int c = 0; c < 3; ++c)
        for (std::size_t g = 0; g < G; ++g)
          a.strain[static_cast<std::size_t>(c)][g].values.push_back(
              mean_or_nan(sum[g][static_cast<std::size_t>(c)], wsum[g][static_cast<std::size_t>(c)]));
    }
    for (int c = 0; c < 3; ++c) {
      auto& v = a.strain[static_cast<std::size_t>(c)];
      std::vector<GroupCurve> kept;
      for (auto& g : v) {
        if (g.count == 0) continue;
        g.peak = find_peak(g.values, a.times_ms, a.ed_frame);
        kept.push_back(std::move(g));
      }
      v = std::move(kept);
    }
  }
  return a;
}

Peak directed_peak(const std::vector<double>& v, const std::vector<double>& t, int ed, int direction,
                   double offset) {
  PROHEART_ASSERT(direction == 1 || direction == -1, "directed_peak: direction must be +1 or -1");
  PROHEART_ASSERT(v.size() == t.size() && ed >= 0 && static_cast<std::size_t>(ed) < t.size(),
                  "directed_peak: sizes");
  Peak p;
  p.value = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) continue;
    const double x = v[i] - offset;
    if (p.frame < 0 || direction * x > direction * p.value) {
      p.value = x;
      p.frame = static_cast<int>(i);
    }
  }
  if (p.frame >= 0) {
    p.time_ms = t[static_cast<std::size_t>(p.frame)];
    p.time_to_peak_ms = p.time_ms - t[static_cast<std::size_t>(ed)];
  }
  return p;
}

bool AhaSegmentPeaks::any() const {
  auto finite = [](const PerSegment& a) { return std::any_of(a.begin(), a.end(), [](double x) { return std::isfinite(x); }); };
  return finite(strain[0]) || finite(strain[1]) || finite(strain[2]) || finite(thickening_percent);
}

AhaSegmentPeaks aha_segment_peaks(const MotionAnalysis& a) {
  AhaSegmentPeaks s;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (auto* x : {&s.thickness_ed_mm, &s.thickening_percent, &s.thickening_time_ms}) x->fill(nan);
  for (int c = 0; c < 3; ++c) {
    s.strain[static_cast<std::size_t>(c)].fill(nan);
    s.strain_time_ms[static_cast<std::size_t>(c)].fill(nan);
  }
  const double t0 = a.times_ms.front();
  // The segment of a group named "1".."17"; 0 for "global" or a level.
  auto segment = [](const std::string& g) {
    if (g.empty() || g.size() > 2 || !std::all_of(g.begin(), g.end(), [](char ch) { return ch >= '0' && ch <= '9'; }))
      return 0;
    const int n = std::stoi(g);
    return n >= 1 && n <= AhaSegmentPeaks::kSegments ? n : 0;
  };
  static constexpr int kDirection[3] = {+1, -1, -1};  // radial thickens, circumferential and longitudinal shorten
  for (int c = 0; c < 3; ++c)
    for (const GroupCurve& g : a.strain[static_cast<std::size_t>(c)]) {
      const int n = segment(g.group);
      if (n == 0 || g.count == 0) continue;
      const Peak p = directed_peak(g.values, a.times_ms, a.ed_frame, kDirection[c]);
      if (p.frame < 0) continue;
      s.strain[static_cast<std::size_t>(c)][static_cast<std::size_t>(n - 1)] = p.value;
      s.strain_time_ms[static_cast<std::size_t>(c)][static_cast<std::size_t>(n - 1)] = p.time_ms - t0;
    }
  if (a.thickness_by_aha)
    for (const GroupCurve& g : a.thickness_mm) {
      const int n = segment(g.group);
      if (n == 0 || g.count == 0) continue;
      const double h0 = g.values[static_cast<std::size_t>(a.ed_frame)];
      const Peak p = directed_peak(g.values, a.times_ms, a.ed_frame, +1);
      if (p.frame < 0 || !std::isfinite(h0) || h0 <= 0) continue;
      const auto i = static_cast<std::size_t>(n - 1);
      s.thickness_ed_mm[i] = h0;
      s.thickening_percent[i] = 100.0 * (p.value - h0) / h0;
      s.thickening_time_ms[i] = p.time_ms - t0;
    }
  return s;
}

const std::string& aha_segment_name(int s) {
  static const std::array<std::string, 17> names = {
      "basal anterior",    "basal anteroseptal", "basal inferoseptal", "basal inferior", "basal inferolateral",
      "basal anterolateral", "mid anterior",     "mid anteroseptal",   "mid inferoseptal", "mid inferior",
      "mid inferolateral", "mid anterolateral",  "apical anterior",    "apical septal",  "apical inferior",
      "apical lateral",    "apex"};
  PROHEART_ASSERT(s >= 1 && s <= 17, "aha_segment_name: segment " << s << " not in 1..17");
  return names[static_cast<std::size_t>(s - 1)];
}

namespace {

nlohmann::json peak_json(const Peak& p, const std::string& unit) {
  return {{"value_" + unit, p.value}, {"frame", p.frame}, {"time_ms", p.time_ms}, {"time_to_peak_ms", p.time_to_peak_ms}};
}

nlohmann::json nan_to_null(const std::vector<double>& v) {
  nlohmann::json j = nlohmann::json::array();
  for (double x : v) j.push_back(std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr));
  return j;
}

nlohmann::json ejection_json(const EjectionSummary& s, const std::vector<double>& v) {
  std::vector<double> ml;
  for (double x : v) ml.push_back(x / 1000.0);
  return {{"ed_frame", s.ed_frame},       {"es_frame", s.es_frame},       {"edv_ml", s.edv_mm3 / 1000.0},
          {"esv_ml", s.esv_mm3 / 1000.0}, {"sv_ml", s.sv_mm3 / 1000.0},   {"ef_percent", s.ef_percent},
          {"edv_mm3", s.edv_mm3},         {"esv_mm3", s.esv_mm3},         {"volume_ml", ml}};
}

nlohmann::json groups_json(const std::vector<GroupCurve>& g, const std::string& unit) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& c : g)
    j[c.group] = {{"count", c.count}, {"values_" + unit, nan_to_null(c.values)}, {"peak", peak_json(c.peak, unit)}};
  return j;
}

}  // namespace

nlohmann::json to_json(const MotionAnalysis& a) {
  nlohmann::json j;
  j["conventions"] = {
      {"reference_frame", "end-diastole (frame of the largest LV volume); rotation, radial contraction, "
                          "thickening and strain are relative to it"},
      {"long_axis", "eigenvector of the largest second moment of the closed LV cavity volume at ED, fixed "
                    "for the sequence, oriented base -> apex"},
      {"levels", "normalised axial coordinate 0 = base plane, 1 = endocardial apex; base < " +
                     std::to_string(a.level_bounds[0]) + " <= equator < " + std::to_string(a.level_bounds[1]) +
                     " <= apex"},
      {"rotation", "degrees; counter-clockwise seen from the apex is positive (right-handed about the "
                   "base->apex direction)"},
      {"twist", "mean apical rotation - mean basal rotation (deg); torsion = twist / base-apex length"},
      {"radial_contraction", "100 (r_ED - r) / r_ED (%), r = distance to the long axis; positive inward"},
      {"thickness", a.thickness_by_aha ? "mean distance (mm) from outer-wall vertices (epi and RV side of the "
                                         "septum) of each AHA segment to the LV endocardium"
                                       : "mean distance (mm) from epi vertices of each level to the LV endocardium"},
      {"strain", "Green-Lagrange E = (F^T F - I)/2 from ED, n^T E n along radial, circumferential (axis x "
                 "radial) and longitudinal (base->apex) directions at the tet centroid; ED-volume-weighted means"},
      {"peak", "largest absolute value; for thickness, of the change from ED"}};
  j["units"] = {{"length", "mm"}, {"volume", "ml (1 ml = 1000 mm^3)"}, {"time", "ms"}, {"angle", "deg"},
                {"strain", "dimensionless"}};
  j["times_ms"] = a.times_ms;
  j["ed_frame"] = a.ed_frame;
  j["es_frame"] = a.es_frame;
  j["ed_time_ms"] = a.times_ms[static_cast<std::size_t>(a.ed_frame)];
  j["es_time_ms"] = a.times_ms[static_cast<std::size_t>(a.es_frame)];
  j["lv"] = ejection_json(a.lv, a.lv_volume_mm3);
  if (!a.rv_volume_mm3.empty()) j["rv"] = ejection_json(a.rv, a.rv_volume_mm3);
  const auto v3 = [](const Vec3& v) { return std::vector<double>{v.x(), v.y(), v.z()}; };
  j["long_axis"] = {{"origin_mm", v3(a.axis.origin)},         {"direction_base_to_apex", v3(a.axis.direction)},
                    {"base_point_mm", v3(a.axis.base_point)}, {"apex_point_mm", v3(a.axis.apex_point)},
                    {"base_apex_length_mm", a.axis.length_mm}};
  j["level_bounds"] = a.level_bounds;
  nlohmann::json lv = nlohmann::json::object();
  for (const auto& l : a.levels) {
    nlohmann::json s;
    for (int k = 0; k < 3; ++k) {
      const auto& n = level_names()[static_cast<std::size_t>(k)];
      s["levels"][n] = {{"point_count", l.point_count[static_cast<std::size_t>(k)]},
                        {"mean_axial_position_mm", l.mean_axial_mm[static_cast<std::size_t>(k)]},
                        {"rotation_deg", nan_to_null(l.rotation_deg[static_cast<std::size_t>(k)])},
                        {"radial_contraction_percent", nan_to_null(l.radial_pct[static_cast<std::size_t>(k)])}};
    }
    s["twist_deg"] = nan_to_null(l.twist_deg);
    s["torsion_deg_per_mm"] = nan_to_null(l.torsion_deg_per_mm);
    s["peak_twist"] = peak_json(l.peak_twist, "deg");
    s["peak_torsion_deg_per_cm"] = 10.0 * l.peak_twist.value / a.axis.length_mm;
    lv[l.name] = s;
  }
  j["motion"] = lv;
  if (const LevelCurves* t = a.level_curves(a.twist_surface)) {
    j["summary"] = {{"twist_surface", a.twist_surface},
                    {"peak_twist_deg", t->peak_twist.value},
                    {"peak_twist_time_ms", t->peak_twist.time_ms},
                    {"peak_torsion_deg_per_mm", t->peak_twist.value / a.axis.length_mm},
                    {"peak_torsion_deg_per_cm", 10.0 * t->peak_twist.value / a.axis.length_mm}};
  }
  j["summary"]["lv_edv_ml"] = a.lv.edv_mm3 / 1000.0;
  j["summary"]["lv_esv_ml"] = a.lv.esv_mm3 / 1000.0;
  j["summary"]["lv_sv_ml"] = a.lv.sv_mm3 / 1000.0;
  j["summary"]["lv_ef_percent"] = a.lv.ef_percent;
  if (!a.rv_volume_mm3.empty()) j["summary"]["rv_ef_percent"] = a.rv.ef_percent;
  j["summary"]["radial_surface"] = a.radial_surface;
  if (!a.thickness_mm.empty()) {
    j["thickness"] = {{"by", a.thickness_by_aha ? "aha_segment" : "level"},
                      {"groups", groups_json(a.thickness_mm, "mm")}};
  }
  static const char* comp[3] = {"radial", "circumferential", "longitudinal"};
  for (int c = 0; c < 3; ++c)
    if (!a.strain[static_cast<std::size_t>(c)].empty())
      j["strain"][comp[c]] = groups_json(a.strain[static_cast<std::size_t>(c)], "1");
  const AhaSegmentPeaks sp = aha_segment_peaks(a);
  if (sp.any()) {
    auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
    nlohmann::json segs = nlohmann::json::object();
    for (int n = 1; n <= AhaSegmentPeaks::kSegments; ++n) {
      const auto i = static_cast<std::size_t>(n - 1);
      nlohmann::json e = {{"name", aha_segment_name(n)}};
      for (int c = 0; c < 3; ++c) {
        e["peak_" + std::string(comp[c]) + "_strain_percent"] = num(100.0 * sp.strain[static_cast<std::size_t>(c)][i]);
        e["time_to_peak_" + std::string(comp[c]) + "_strain_ms"] = num(sp.strain_time_ms[static_cast<std::size_t>(c)][i]);
      }
      e["ed_thickness_mm"] = num(sp.thickness_ed_mm[i]);
      e["peak_thickening_percent"] = num(sp.thickening_percent[i]);
      e["time_to_peak_thickening_ms"] = num(sp.thickening_time_ms[i]);
      segs[std::to_string(n)] = e;
    }
    j["aha_segments"] = {
        {"conventions",
         {{"peak_strain", "extreme of the segment's mean strain curve in the physiological direction: maximum for "
                          "radial, minimum for circumferential and longitudinal (percent = 100 x Green-Lagrange)"},
          {"peak_thickening", "100 (max_t h - h_ED) / h_ED, h the segment's mean wall thickness (percent)"},
          {"time_to_peak", "ms from the first frame of the series (t_peak - t_0), t_0 = " + std::to_string(a.times_ms.front()) + " ms"},
          {"missing", "null: the model has no tets / outer-wall vertices of that segment, or the quantity was not computed"}}},
        {"segments", segs}};
  }
  j["notes"] = a.notes;
  return j;
}

}  // namespace proheart
