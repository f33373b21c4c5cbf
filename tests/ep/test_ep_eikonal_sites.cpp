// Eikonal activation against exact travel times (planar fronts are exact for the P1 local
// solver; point sources converge), blocked tissue, the eikonal map against Aliev-Panfilov's,
// and the Durrer-like early sites on a synthetic LV/RV geometry.

#include <gtest/gtest.h>

#include <set>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "ep/cv_calibration.h"
#include "ep/eikonal.h"
#include "ep/monodomain.h"
#include "ep/sites.h"
#include "synthetic_ventricles.h"
#include "tetmesh/structured.h"

namespace proheart {
namespace {

TetMesh box(const Vec3& size, double h) { return structured_box(Vec3::Zero(), size, h); }

Points fibres_of(const TetMesh& m, const Vec3& f) {
  Points F(m.tet_count(), 3);
  for (Eigen::Index t = 0; t < m.tet_count(); ++t) F.row(t) = f.normalized().transpose();
  return F;
}

std::vector<int> face_x0(const TetMesh& m) {
  std::vector<int> v;
  for (Eigen::Index i = 0; i < m.point_count(); ++i)
    if (m.points(i, 0) < 1e-9) v.push_back(static_cast<int>(i));
  return v;
}

TEST(Eikonal, IsotropicPlanarFrontIsExact) {
  const TetMesh m = box(Vec3(10, 6, 4), 0.5);
  EikonalParams p;
  p.cv_mm_per_ms = 0.5;
  p.sources = {{face_x0(m), 3.0}};
  auto R = eikonal_activation(m, p);
  double err = 0;
  for (Eigen::Index i = 0; i < m.point_count(); ++i) err = std::max(err, std::abs(R.activation_ms[i] - (3.0 + m.points(i, 0) / 0.5)));
  EXPECT_LT(err, 1e-9);
}

// With fibres at 30 deg the planar front is still exact for the P1 local solver (T is linear),
// provided every node's domain of dependence carries planar data. The characteristics run along
// V e_x, tilted toward the fibre, so they enter the box through the x = 0 face AND the y = 0 face:
// both get the planar times. (Feeding only x = 0 leaves a region near y = 0 whose true solution
// is not planar; a first-order monotone scheme smears that difference across the characteristics,
// so the error there decays with the distance from the region, not abruptly: that is the second
// half of this test, the monotone scheme's T >= the planar field.)
TEST(Eikonal, AnisotropicPlanarFrontIsExact) {
  const TetMesh m = box(Vec3(10, 6, 4), 0.5);
  EikonalParams p;
  p.cv_mm_per_ms = 0.5;
  p.r = 0.25;
  const Vec3 f(std::cos(M_PI / 6), std::sin(M_PI / 6), 0);
  p.fibres = fibres_of(m, f);
  // The eikonal sqrt(grad T^T V grad T) = 1 with grad T = e_x / v gives v = sqrt(e_x^T V e_x)
  // = cv sqrt(r + (1 - r) f_x^2).
  const double v = 0.5 * std::sqrt(0.25 + 0.75 * f.x() * f.x());
  auto planar = [&](Eigen::Index i) { return 3.0 + m.points(i, 0) / v; };
  for (Eigen::Index i = 0; i < m.point_count(); ++i)
    if (m.points(i, 0) < 1e-9 || m.points(i, 1) < 1e-9) p.sources.push_back({{static_cast<int>(i)}, planar(i)});
  EikonalResult R = eikonal_activation(m, p);
  double err = 0;
  for (Eigen::Index i = 0; i < m.point_count(); ++i) err = std::max(err, std::abs(R.activation_ms[i] - planar(i)));
  std::printf("  anisotropic planar front, inflow faces x = 0 and y = 0: max error %.2e ms over %ld nodes\n", err,
              static_cast<long>(m.point_count()));
  EXPECT_LT(err, 1e-6);

  // Only the x = 0 face: characteristics from it cover y - x tan(tilt) >= 0. Never earlier than
  // the planar field (monotone scheme), and the error falls with the distance from the edge of
  // the covered region.
  p.sources = {{face_x0(m), 3.0}};
  R = eikonal_activation(m, p);
  const double tilt = 0.75 * f.x() * f.y() / (0.25 + 0.75 * f.x() * f.x());
  double prev = 1e9;
  for (double margin : {0.5, 1.5, 3.0}) {
    double e = 0, below = 0;
    for (Eigen::Index i = 0; i < m.point_count(); ++i) {
      below = std::min(below, R.activation_ms[i] - planar(i));
      if (m.points(i, 1) - m.points(i, 0) * tilt >= margin) e = std::max(e, R.activation_ms[i] - planar(i));
    }
    std::printf("  x = 0 face only: max error %.2e ms at >= %.1f mm from the covered region's edge\n", e, margin);
    EXPECT_GT(below, -1e-9);
    EXPECT_LT(e, prev);
    prev = e;
  }
}

TEST(Eikonal, PointSourceConvergesToMetricDistance) {
  const double cv = 0.6, r = 0.25;
  double prev = 1e9;
  for (double h : {1.0, 0.5, 0.25}) {
    const TetMesh m = box(Vec3(12, 12, 6), h);
    EikonalParams p;
    p.cv_mm_per_ms = cv;
    p.r = r;
    p.fibres = fibres_of(m, Vec3(1, 0, 0));
    const Vec3 c(6, 6, 3);
    auto exact = [&](const Vec3& d) { return std::sqrt(d.x() * d.x() + (d.y() * d.y() + d.z() * d.z()) / r) / cv; };
    // Standard FMM start: the nodes within 1.5 mm of the point get their exact times (the
    // first-order error of a point start would otherwise dominate).
    for (Eigen::Index i = 0; i < m.point_count(); ++i) {
      const Vec3 d = m.points.row(i).transpose() - c;
      if (d.norm() <= 1.5 + 1e-9) p.sources.push_back({{static_cast<int>(i)}, exact(d)});
    }
    const auto R = eikonal_activation(m, p);
    double e = 0;
    int n = 0;
    for (Eigen::Index i = 0; i < m.point_count(); ++i) {
      const Vec3 d = m.points.row(i).transpose() - c;
      if (d.norm() < 3) continue;
      e += std::abs(R.activation_ms[i] - exact(d)) / exact(d);
      ++n;
    }
    e /= n;
    std::printf("  point source, h %.2f: mean relative error %.4f (%ld local solves, %.1f ms)\n", h, e, R.updates, R.wall_ms);
    EXPECT_LT(e, prev);
    prev = e;
  }
  EXPECT_LT(prev, 0.03);
}

TEST(Eikonal, BlockedTissueAndBadInput) {
  const TetMesh m = box(Vec3(10, 4, 2), 0.5);
  EikonalParams p;
  p.sources = {{face_x0(m), 0.0}};
  // A full wall of zero conductivity at x in [4, 5]: everything beyond stays unreached (-1).
  p.tet_scale.assign(m.tet_count(), 1.0);
  for (int t : tets_in_sphere(m, Vec3(4.5, 2, 1), 100)) {
    Vec3 g = Vec3::Zero();
    for (int a = 0; a < 4; ++a) g += m.points.row(m.tets(t, a)).transpose() / 4;
    if (g.x() > 4 && g.x() < 5) p.tet_scale[t] = 0;
  }
  const auto R = eikonal_activation(m, p);
  for (Eigen::Index i = 0; i < m.point_count(); ++i) {
    if (m.points(i, 0) > 5.01) {
      EXPECT_EQ(R.activation_ms[i], -1.0);
    }
    if (m.points(i, 0) < 3.99) {
      EXPECT_NEAR(R.activation_ms[i], m.points(i, 0) / p.cv_mm_per_ms, 1e-9);
    }
  }
  p.fibres = fibres_of(m, Vec3(1, 0, 0));
  p.fibres.row(3).setZero();
  try {
    eikonal_activation(m, p, "heart.h5");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "fibres[3]");
  }
  p.fibres.resize(0, 3);
  p.sources = {{{static_cast<int>(m.point_count())}, 0.0}};
  EXPECT_THROW(eikonal_activation(m, p), InputError);
}

TEST(Eikonal, AgreesWithAlievPanfilovOnASlab) {
  // Slab 20 x 20 x 0.5 mm, fibres along x, corner stimulus. The eikonal gets the velocities the
  // monodomain model has on a cable of the same h and dt (the planar speeds); the residual is
  // the curvature and stimulus effects the eikonal ignores.
  const double h = 0.25;
  StructuredBoxParams bp;
  bp.cells = Vec3i(80, 80, 2);
  bp.spacing = Vec3(h, h, h);
  const TetMesh m = structured_box(bp);
  MonodomainParams mp;
  mp.units.ms_per_unit = 2.4;
  mp.scheme = EpScheme::strang;
  mp.dt_ms = 0.1;
  mp.conductivity.d0 = d0_for_front_speed(mp.model, 0.6, 2.4);
  mp.conductivity.r = 0.25;
  CableParams cp;
  cp.h = h;
  cp.ep = mp;
  const double along = measure_cable_cv(cp).cv_mm_per_ms;
  mp.conductivity.fibres = fibres_of(m, Vec3(1, 0, 0));
  const MonodomainSolver solver(m, mp, "slab");
  Stimulus s;
  s.nodes = nodes_in_sphere(m.points, Vec3(0, 0, 0), 1.5);
  s.duration_ms = 4.8;
  EpRunSettings rs;
  rs.duration_ms = 100;
  rs.stimuli = {s};
  const auto ap = solver.run(rs);
  EikonalParams ep;
  ep.cv_mm_per_ms = along;
  ep.r = 0.25;
  ep.fibres = mp.conductivity.fibres;
  // Start the eikonal from the AP activation of the stimulated nodes.
  for (int v : s.nodes) ep.sources.push_back({{v}, ap.activation_ms[v]});
  const auto ek = eikonal_activation(m, ep);
  long n = 0;
  const double rms = rms_difference_ms(ap.activation_ms, ek.activation_ms, &n);
  double tmax = 0;
  for (double t : ap.activation_ms) tmax = std::max(tmax, t);
  std::printf("  slab: AP total activation %.1f ms, eikonal (cv %.3f) vs AP RMS %.2f ms over %ld nodes; eikonal %.1f ms, AP %.0f ms\n",
              tmax, along, rms, n, ek.wall_ms, ap.wall_ms);
  EXPECT_EQ(n, m.point_count());
  EXPECT_LT(rms, 0.05 * tmax);
}

TEST(DurrerSites, PlacedFromAnatomy) {
  // LV wall r in [20, 30] mm, apex z = 0 (closed endocardium), base z = 60, RV on the +x side.
  const auto v = test::synthetic_ventricles(3, 48, 20);
  const auto sites = durrer_sites(v.mesh, v.surfaces);
  ASSERT_EQ(sites.size(), 4u);
  auto angle = [](const Vec3& c) { return std::atan2(c.y(), c.x()) * 180 / M_PI; };
  std::map<std::string, ActivationSite> by;
  for (const auto& s : sites) {
    by[s.stimulus.name] = s;
    std::printf("  %-24s side %s centre (%.1f, %.1f, %.1f) theta %.0f deg, %zu nodes\n", s.stimulus.name.c_str(),
                s.side.c_str(), s.center.x(), s.center.y(), s.center.z(), angle(s.center), s.stimulus.nodes.size());
    EXPECT_FALSE(s.stimulus.nodes.empty());
    for (int i : s.stimulus.nodes) EXPECT_LE((v.mesh.points.row(i).transpose() - s.center).norm(), 6.0 + 1e-9);
  }
  // Septum toward the RV (+x), anterior = +y (RAS), heights from the apex (z = 0) to the base (z = 60).
  EXPECT_NEAR(angle(by["lv_septal"].center), 0, 8);
  EXPECT_NEAR(by["lv_septal"].center.z(), 30, 3.1);
  EXPECT_NEAR(angle(by["lv_anterior_paraseptal"].center), 45, 8);
  EXPECT_NEAR(by["lv_anterior_paraseptal"].center.z(), 39, 3.1);
  EXPECT_NEAR(angle(by["lv_posterior_paraseptal"].center), -45, 8);
  EXPECT_NEAR(by["lv_posterior_paraseptal"].center.z(), 21, 3.1);
  EXPECT_EQ(by["rv_anterior"].side, "rv");
  EXPECT_GT(angle(by["rv_anterior"].center), 30);
  EXPECT_NEAR(std::hypot(by["rv_anterior"].center.x(), by["rv_anterior"].center.y()), 30, 1e-6);
  // A radius smaller than the node spacing still gives each site its min_nodes nearest nodes.
  DurrerSiteParams tiny;
  tiny.radius_mm = 0.1;
  for (const auto& s : durrer_sites(v.mesh, v.surfaces, tiny)) {
    ASSERT_EQ(static_cast<int>(s.stimulus.nodes.size()), tiny.min_nodes) << s.stimulus.name;
    const auto& surf = v.surfaces.at(s.side == "lv" ? "lv_endo" : "rv_endo");
    double farthest = 0;
    for (int i : s.stimulus.nodes) farthest = std::max(farthest, (v.mesh.points.row(i).transpose() - s.center).norm());
    // No node of the surface outside the site is nearer than its farthest node.
    for (Eigen::Index f = 0; f < surf.rows(); ++f)
      for (int a = 0; a < 3; ++a) {
        const int j = surf(f, a);
        if (std::find(s.stimulus.nodes.begin(), s.stimulus.nodes.end(), j) == s.stimulus.nodes.end()) {
          EXPECT_GE((v.mesh.points.row(j).transpose() - s.center).norm(), farthest - 1e-9) << s.stimulus.name;
        }
      }
  }
  // An LV-only model (no rv_endo): the three LV sites, on the LV endocardium.
  auto no_rv = v.surfaces;
  no_rv.erase("rv_endo");
  const auto lv_only = durrer_sites(v.mesh, no_rv, {}, "heart.h5");
  ASSERT_EQ(lv_only.size(), 3u);
  const auto& lv_tris = v.surfaces.at("lv_endo");
  std::set<int> lv_nodes(lv_tris.data(), lv_tris.data() + lv_tris.size());
  for (const auto& s : lv_only) {
    EXPECT_EQ(s.side, "lv");
    for (int i : s.stimulus.nodes) EXPECT_TRUE(lv_nodes.count(i)) << s.stimulus.name;
  }
  // Without the LV endocardium there is nothing to place them on.
  auto no_lv = v.surfaces;
  no_lv.erase("lv_endo");
  try {
    durrer_sites(v.mesh, no_lv, {}, "heart.h5");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "surfaces/lv_endo");
    EXPECT_EQ(e.file(), "heart.h5");
  }
}

}  // namespace
}  // namespace proheart
