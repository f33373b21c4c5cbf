// The phantom's synthetic atlas: zones that partition the myocardium as documented, and a fibre
// field that follows the helix law on the analytic LV endocardium and epicardium.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "phantom/phantom.h"
#include "phantom/phantom_atlas.h"
#include "phantom/phantom_render.h"

namespace proheart {
namespace {
}

TEST(PhantomAtlas, ZonesPartitionTheMyocardiumWhereTheHeaderSays) {
  const Phantom ph;
  const PhantomParams& p = ph.params();
  // Monte Carlo over the bounding box: zone > 0 exactly where the label is myocardium, and the
  // zone volumes add up to the analytic myocardium volume.
  std::mt19937_64 rng(7);
  const double R = p.rv_center_x_mm + p.rv_radius_x_mm + p.rv_wall_mm, Y = p.rv_radius_y_mm + p.rv_wall_mm;
  const double zlo = -(p.lv_endo_half_length_mm + p.lv_apex_wall_mm), zhi = p.base_height_mm;
  const double xlo = -(p.lv_endo_radius_mm + p.lv_wall_mm);
  std::uniform_real_distribution<double> ux(xlo, R), uy(-Y, Y), uz(zlo, zhi);
  const int n = 400000;
  std::vector<int> count(8, 0);
  for (int s = 0; s < n; ++s) {
    const Vec3 X(ux(rng), uy(rng), uz(rng));
    const int zone = phantom_atlas_zone(ph, ph.to_world(X));
    bool rv_wall = false;
    const bool myo = ph.label_ed_local(X, &rv_wall) == kPhantomMyocardium;
    ASSERT_EQ(zone > 0, myo) << X.transpose();
    ++count[static_cast<std::size_t>(zone)];
    if (!myo) continue;
    const bool basal = X.z() > 0.5 * (p.base_height_mm + ph.apex_level_mm());
    if (rv_wall) {
      EXPECT_EQ(zone, basal ? kZoneBasalRv : kZoneApicalRv);
    } else if (!basal) {
      EXPECT_EQ(zone, kZoneApicalLvEpi);
    } else if (zone == kZoneDorsobasalLvEpi) {
      EXPECT_LT(X.y(), 0);
    } else if (zone == kZoneBasalLvEpi) {
      EXPECT_GT(X.y(), 0);
    }
  }
  const double box = (R - xlo) * 2 * Y * (zhi - zlo) / 1000;
  double myo_ml = 0;
  for (int z = 1; z <= kAtlasZoneCount; ++z) {
    EXPECT_GT(count[static_cast<std::size_t>(z)], n / 500) << atlas_zone_name(z) << " is (nearly) empty";
    myo_ml += box * count[static_cast<std::size_t>(z)] / n;
  }
  const double sigma = box * std::sqrt(myo_ml / box * (1 - myo_ml / box) / n);
  EXPECT_NEAR(myo_ml, ph.myocardium_volume_ml(), 4 * sigma);
}

TEST(PhantomAtlas, FibresFollowTheHelixLawOnTheLvEndoAndEpicardium) {
  PhantomParams p;
  p.long_axis = {0.2, -0.1, 1};  // oblique placement: the field is returned in world coordinates
  p.rv_direction = {1, 0.3, 0};
  const Phantom ph(p);
  const double a = p.lv_endo_radius_mm, c = p.lv_endo_half_length_mm;
  const double A = a + p.lv_wall_mm, C = c + p.lv_apex_wall_mm;
  // Points just inside the wall from the endocardium (s ~ 0) and the epicardium (s ~ 1) of the
  // posterior LV free wall (theta = -120 degrees, away from the RV), at several heights.
  for (double t : {-0.6, -0.3, 0.0, 0.2}) {
    for (int side = 0; side < 2; ++side) {
      const double ar = side == 0 ? a : A, cr = side == 0 ? c : C;
      const double eps = side == 0 ? 1e-4 : -1e-4;  // into the wall
      const double th = -120 * kPi / 180, z = t * cr, r = ar * std::sqrt(1 - t * t);
      Vec3 X(r * std::cos(th), r * std::sin(th), z);
      const Vec3 n = Vec3(X.x() / (ar * ar), X.y() / (ar * ar), X.z() / (cr * cr)).normalized();
      X += eps * n;
      const Vec3 f = ph.rotation().transpose() * phantom_fibre(ph, ph.to_world(X));
      EXPECT_NEAR(f.norm(), 1, 1e-12);
      EXPECT_NEAR(f.dot(n), 0, 1e-3) << "fibre not tangent to the wall";
      // Helix angle against the circumferential direction about the long axis.
      const Vec3 ec = Vec3::UnitZ().cross(n).normalized(), el = n.cross(ec);
      double alpha = std::atan2(f.dot(el), f.dot(ec)) * 180 / kPi;
      if (alpha > 90) alpha -= 180;
      if (alpha <= -90) alpha += 180;
      EXPECT_NEAR(alpha, side == 0 ? 60 : -60, 0.05) << "t " << t << " side " << side;
    }
  }
  EXPECT_EQ(phantom_fibre(ph, ph.to_world(Vec3(0, 0, 0))), Vec3::Zero());  // LV blood
}

TEST(PhantomAtlas, RenderedImagesMatchThePointQueries) {
  const Phantom ph;
  const ImageGeometry g = phantom_default_geometry(ph, Vec3::Constant(4.0), 4);
  const Labels3 zones = render_phantom_atlas_zones(ph, g);
  const VectorImage3 fib = render_phantom_fibres(ph, g);
  const Labels3 labels = render_phantom_labels(ph, g, 0);
  std::set<int> seen;
  for (std::size_t v = 0; v < zones.size(); ++v) {
    ASSERT_EQ(zones[v] > 0, labels[v] == kPhantomMyocardium);
    ASSERT_EQ(fib[v].norm() > 0.5f, labels[v] == kPhantomMyocardium);
    seen.insert(zones[v]);
  }
  EXPECT_EQ(seen.size(), 8u);  // background and the seven zones
}

}  // namespace proheart
