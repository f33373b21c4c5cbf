// AHA 17-segment volumes on a mesh of the biventricular phantom against their analytic values.
//
// The phantom's LV wall is the shell between two concentric spheroids, so a level's LV wall
// volume is a difference of ellipsoid slabs, and a segment takes the share of its level given
// by its angular width. The widths follow from the RV insertions: the septum spans the angle
// between them, 2w, where w is the RV cavity crescent's half-angle at its widest within the
// middle fifth of the LV cavity's length (where lib/anatomy looks for the insertions). Basal and
// mid levels: two septal segments of w each and four free-wall segments of (360 - 2w) / 4;
// apical level: four of 90 degrees; the cap (17) is the wall beyond the endocardial apex.

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "aha_volumes.h"
#include "anatomy/aha.h"
#include "anatomy/lv_axes.h"
#include "anatomy/surface_tags.h"
#include "phantom/phantom.h"
#include "phantom/phantom_render.h"
#include "tetmesh/voxel_tets.h"

namespace proheart {
namespace {


}  // namespace

TEST(Aha, SegmentVolumesOfThePhantomMatchTheAnalyticVolumes) {
  PhantomParams p;
  p.long_axis = {0.12, -0.08, 1};  // oblique: no voxel centre ties with the base plane
  p.rv_direction = {1, 0.2, 0};
  const Phantom ph(p);
  const Labels3 L = render_phantom_labels(ph, phantom_default_geometry(ph, Vec3::Constant(1.5), 4), 0);
  Mask3 myo = L.like<std::uint8_t>(0);
  for (std::size_t i = 0; i < L.size(); ++i) myo[i] = L[i] == kPhantomMyocardium;
  const TetMesh mesh = tet_mesh_from_voxels(myo);
  const SurfaceMap s = tag_surfaces_from_labels(mesh, L);
  const LvAxes ax = compute_lv_axes(mesh.points, s);
  const std::vector<int> seg = aha_segments(mesh, s, ax);
  std::vector<double> vol = test::segment_volumes(mesh, seg);
  for (double& v : vol) v /= 1000;  // mL

  // Analytic.
  const double a = p.lv_endo_radius_mm, c = p.lv_endo_half_length_mm, A = a + p.lv_wall_mm,
               C = c + p.lv_apex_wall_mm, h = p.base_height_mm;
  double w = 0;
  for (int k = 0; k <= 400; ++k) w = std::max(w, ph.rv_half_angle(h - (0.4 + 0.2 * k / 400.0) * (h + c)));
  const double third = (h + c) / 3;
  auto shell_ml = [&](double z1, double z2) { return (test::ellipsoid_slab(A, C, z1, z2) - test::ellipsoid_slab(a, c, z1, z2)) / 1000; };
  const double basal = shell_ml(h - third, h), mid = shell_ml(h - 2 * third, h - third), apical = shell_ml(-c, h - 2 * third);
  const double cap = test::ellipsoid_slab(A, C, -C, -c) / 1000;
  std::vector<double> truth(18, 0);
  const double septal = w / (2 * kPi), free = (2 * kPi - 2 * w) / 4 / (2 * kPi);
  for (int level = 0; level < 2; ++level) {
    const double v = level == 0 ? basal : mid;
    const int o = 6 * level;
    truth[o + 1] = truth[o + 4] = truth[o + 5] = truth[o + 6] = v * free;
    truth[o + 2] = truth[o + 3] = v * septal;
  }
  for (int k = 13; k <= 16; ++k) truth[static_cast<std::size_t>(k)] = apical / 4;
  truth[17] = cap;

  std::cout << "RV insertion half-angle " << w * 180 / kPi << " deg (mesh: "
            << ax.angle_deg(ax.inferior_insertion) / 2 << ")\nsegment  mesh mL  analytic mL  error %\n";
  for (int k = 1; k <= 17; ++k) {
    const double err = 100 * (vol[static_cast<std::size_t>(k)] - truth[static_cast<std::size_t>(k)]) /
                       truth[static_cast<std::size_t>(k)];
    std::cout << k << "  " << vol[static_cast<std::size_t>(k)] << "  " << truth[static_cast<std::size_t>(k)] << "  " << err
              << "\n";
  }
  // Each level's LV wall (the sum of its segments): the RV free wall must be left out and the
  // levels cut at the right heights.
  auto sum = [](const std::vector<double>& v, int k0, int k1) {
    double x = 0;
    for (int k = k0; k <= k1; ++k) x += v[static_cast<std::size_t>(k)];
    return x;
  };
  EXPECT_NEAR(sum(vol, 1, 6), basal, 0.05 * basal);
  EXPECT_NEAR(sum(vol, 7, 12), mid, 0.05 * mid);
  EXPECT_NEAR(sum(vol, 13, 16), apical, 0.05 * apical);
  EXPECT_NEAR(vol[17], cap, 0.08 * cap);
  // The insertions give the septum's width within a few degrees of the crescent's.
  EXPECT_NEAR(ax.angle_deg(ax.inferior_insertion) / 2, w * 180 / kPi, 6.0);
  // Segments: within 25%. (Measured: the septal ones 6-12% low, the free-wall ones 6-21% high:
  // the insertions come out ~5 degrees inside the crescent's widest ends, and RV free-wall tets
  // at the junctions with the LV count as LV.)
  for (int k = 1; k <= 16; ++k)
    EXPECT_NEAR(vol[static_cast<std::size_t>(k)], truth[static_cast<std::size_t>(k)], 0.25 * truth[static_cast<std::size_t>(k)])
        << "segment " << k;
}

}  // namespace proheart
