#include "ep/sites.h"

#include <algorithm>
#include <cmath>
#include <set>


#include "core/error.h"

namespace proheart {

std::vector<int> nodes_in_sphere(const Points& P, const Vec3& c, double r) {
  std::vector<int> out;
  for (Eigen::Index i = 0; i < P.rows(); ++i)
    if ((P.row(i).transpose() - c).squaredNorm() <= r * r) out.push_back(static_cast<int>(i));
  return out;
}

std::vector<int> tets_in_sphere(const TetMesh& m, const Vec3& c, double r) {
  std::vector<int> out;
  for (Eigen::Index t = 0; t < m.tet_count(); ++t) {
    Vec3 g = Vec3::Zero();
    for (int a = 0; a < 4; ++a) g += m.points.row(m.tets(t, a)).transpose();
    if ((g / 4 - c).squaredNorm() <= r * r) out.push_back(static_cast<int>(t));
  }
  return out;
}

void scale_conductivity(std::vector<double>& s, Eigen::Index m, const std::vector<int>& tets, double f) {
  PROHEART_REQUIRE(std::isfinite(f) && f >= 0, "pathology", "conductivity_factor", "must be >= 0, got " << f);
  if (s.empty()) s.assign(static_cast<std::size_t>(m), 1.0);
  for (int t : tets) s[static_cast<std::size_t>(t)] *= f;
}

std::vector<int> tets_with_labels(const std::vector<int>& tl, const std::vector<int>& labels) {
  const std::set<int> want(labels.begin(), labels.end());
  std::vector<int> out;
  for (std::size_t t = 0; t < tl.size(); ++t)
    if (want.count(tl[t])) out.push_back(static_cast<int>(t));
  return out;
}

namespace {

std::vector<int> surface_nodes(const std::map<std::string, Triangles>& s, const std::string& name,
                               Eigen::Index n, const std::string& source) {
  const auto it = s.find(name);
  PROHEART_REQUIRE(it != s.end() && it->second.rows() > 0, source, "surfaces/" + name,
                   "the model has no \"" << name << "\" surface (needed to place the early activation sites)");
  std::set<int> ids;
  for (Eigen::Index f = 0; f < it->second.rows(); ++f)
    for (int a = 0; a < 3; ++a) {
      const int v = it->second(f, a);
      PROHEART_REQUIRE(v >= 0 && v < n, source, "surfaces/" + name, "vertex " << v << " outside the mesh");
      ids.insert(v);
    }
  return {ids.begin(), ids.end()};
}

bool has_surface(const std::map<std::string, Triangles>& s, const std::string& name) {
  const auto it = s.find(name);
  return it != s.end() && it->second.rows() > 0;
}

}  // namespace

std::vector<ActivationSite> durrer_sites(const TetMesh& mesh, const SurfaceMap& surfaces, const LvAxes& ax,
                                         const DurrerSiteParams& p, const std::string& source) {
  const Points& P = mesh.points;
  const auto lv = surface_nodes(surfaces, "lv_endo", mesh.point_count(), source);
  const bool lv_only = !has_surface(surfaces, "rv_endo");
  const auto rv = lv_only ? std::vector<int>{} : surface_nodes(surfaces, "rv_endo", mesh.point_count(), source);
  PROHEART_REQUIRE(lv_only || ax.has_rv, source, "surfaces/rv_endo",
                   "the LV axes have no RV direction: cannot tell the septum");
  const double len = ax.endo_length_mm;
  PROHEART_REQUIRE(len > 0, source, "surfaces/lv_endo", "degenerate LV (no long axis)");

  auto place = [&](const std::vector<int>& nodes, double theta_deg, double h, const std::string& name,
                   const std::string& side, double onset) {
    const double th = theta_deg * M_PI / 180.0;
    const Vec3 dir = std::cos(th) * ax.rv_direction + std::sin(th) * ax.anterior;
    // Axial coordinate of the target: h = 0 at the endocardial apex, 1 at the base centre.
    const double target = (1.0 - h) * len;
    double best = 1e300;
    int bi = nodes.front();
    for (int i : nodes) {
      const Vec3 x = P.row(i).transpose();
      const double along = ax.axial(x) - target;
      const Vec3 radial = (x - ax.base_center) - ax.axial(x) * ax.axis;
      const double rn = radial.norm();
      const double ang = rn > 0 ? std::acos(std::clamp(radial.dot(dir) / rn, -1.0, 1.0)) : M_PI;
      const double score = along * along / (len * len) + 0.25 * ang * ang;
      if (score < best) { best = score; bi = i; }
    }
    ActivationSite s;
    s.side = side;
    s.center = P.row(bi).transpose();
    s.stimulus.name = name;
    std::vector<std::pair<double, int>> by_distance;
    for (int i : nodes) by_distance.emplace_back((P.row(i).transpose() - s.center).norm(), i);
    std::sort(by_distance.begin(), by_distance.end());
    for (std::size_t q = 0; q < by_distance.size(); ++q)
      if (by_distance[q].first <= p.radius_mm || static_cast<int>(q) < p.min_nodes)
        s.stimulus.nodes.push_back(by_distance[q].second);
    std::sort(s.stimulus.nodes.begin(), s.stimulus.nodes.end());
    s.stimulus.onset_ms = onset;
    s.stimulus.duration_ms = p.duration_ms;
    s.stimulus.amplitude = p.amplitude;
    return s;
  };
  std::vector<ActivationSite> sites = {place(lv, 0, 0.5, "lv_septal", "lv", p.lv_onset_ms),
                                       place(lv, 45, 0.65, "lv_anterior_paraseptal", "lv", p.lv_onset_ms),
                                       place(lv, -45, 0.35, "lv_posterior_paraseptal", "lv", p.lv_onset_ms)};
  if (!lv_only) sites.push_back(place(rv, 60, 0.5, "rv_anterior", "rv", p.rv_onset_ms));
  return sites;
}

std::vector<ActivationSite> durrer_sites(const TetMesh& mesh, const SurfaceMap& surfaces,
                                         const DurrerSiteParams& p, const std::string& source) {
  // Name the model's missing surface before the axes do (they know no file name).
  surface_nodes(surfaces, "lv_endo", mesh.point_count(), source);
  if (has_surface(surfaces, "rv_endo")) surface_nodes(surfaces, "rv_endo", mesh.point_count(), source);
  return durrer_sites(mesh, surfaces, compute_lv_axes(mesh.points, surfaces), p, source);
}

}  // namespace proheart
