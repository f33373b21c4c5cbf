// Rule-based (LDRB) fibres on a voxel mesh of an analytic LV shell: the helix angle follows the
// prescribed law across the wall, fibres are unit, tangent to the wall, and never zero or NaN.

#include <gtest/gtest.h>

#include <cmath>

#include "anatomy/fibres.h"
#include "anatomy/surface_tags.h"
#include "tetmesh/voxel_tets.h"

namespace proheart {
namespace {

constexpr double kA_endo = 25, kC_endo = 45, kA_epi = 35, kC_epi = 55, kBase = 15;

int lv_label(const Vec3& p) {
  if (p.z() > kBase) return 0;
  const double r2 = p.x() * p.x() + p.y() * p.y();
  if (r2 / (kA_endo * kA_endo) + p.z() * p.z() / (kC_endo * kC_endo) < 1) return 2;
  if (r2 / (kA_epi * kA_epi) + p.z() * p.z() / (kC_epi * kC_epi) < 1) return 1;
  return 0;
}

struct LvMesh {
  Labels3 labels;
  TetMesh mesh;
  SurfaceMap surfaces;
};

LvMesh make_lv(double h) {
  const Vec3 lo(-40, -40, -60);
  const Vec3i dims = (Vec3(80, 80, 80) / h).array().ceil().cast<int>();
  LvMesh m{Labels3(ImageGeometry::axis_aligned(dims, Vec3::Constant(h), lo)), {}, {}};
  Mask3 myo = m.labels.like<std::uint8_t>();
  for (int k = 0; k < dims.z(); ++k)
    for (int j = 0; j < dims.y(); ++j)
      for (int i = 0; i < dims.x(); ++i) {
        m.labels(i, j, k) = lv_label(m.labels.index_to_world(Vec3(i, j, k)));
        myo(i, j, k) = m.labels(i, j, k) == 1;
      }
  m.mesh = tet_mesh_from_voxels(myo);
  m.surfaces = tag_surfaces_from_labels(m.mesh, m.labels);
  return m;
}

}  // namespace

TEST(LdrbFibres, HelixAngleFollowsThePrescribedTransmuralLaw) {
  const LvMesh lv = make_lv(1.5);
  LdrbParams p;  // +60 endo to -60 epi
  const FibreField ff = ldrb_fibres(lv.mesh, lv.surfaces, p);
  ASSERT_EQ(ff.fibres.rows(), lv.mesh.tet_count());

  double sum2 = 0, depth_sum2 = 0;
  int n = 0;
  for (Eigen::Index t = 0; t < lv.mesh.tet_count(); ++t) {
    const Vec3 f = ff.fibres.row(t);
    ASSERT_TRUE(f.allFinite()) << "tet " << t;
    ASSERT_NEAR(f.norm(), 1.0, 1e-9);
    ASSERT_NEAR(Vec3(ff.sheets.row(t)).dot(f), 0.0, 1e-9);
    Vec3 c = Vec3::Zero();
    for (int k = 0; k < 4; ++k) c += lv.mesh.points.row(lv.mesh.tets(t, k)).transpose() / 4;
    if (c.z() < -15 || c.z() > 0) continue;  // mid-ventricle, where the wall is nearly a cylinder
    // The voxel mesh's staircase surfaces tilt the transmural gradient in the outer fifths of
    // the wall (normals along the grid axes, not radial): compare in the inner 60%.
    if (ff.transmural[t] < 0.2 || ff.transmural[t] > 0.8) continue;
    const double rho = c.head<2>().norm();
    const double rin = kA_endo * std::sqrt(1 - c.z() * c.z() / (kC_endo * kC_endo));
    const double rout = kA_epi * std::sqrt(1 - c.z() * c.z() / (kC_epi * kC_epi));
    // Laplace across coaxial cylinders: depth = ln(rho / rin) / ln(rout / rin).
    const double depth = std::clamp(std::log(rho / rin) / std::log(rout / rin), 0.0, 1.0);
    const double expected = p.alpha_endo_deg + (p.alpha_epi_deg - p.alpha_endo_deg) * depth;
    const Vec3 er(c.x() / rho, c.y() / rho, 0), ec = Vec3::UnitZ().cross(er), el = er.cross(ec);
    const double measured = helix_angle_deg(f, ec, el);
    sum2 += (measured - expected) * (measured - expected);
    depth_sum2 += (ff.transmural[t] - depth) * (ff.transmural[t] - depth);
    ++n;
  }
  ASSERT_GT(n, 1000);
  const double rms = std::sqrt(sum2 / n), depth_rms = std::sqrt(depth_sum2 / n);
  std::printf("LDRB on a 1.5 mm voxel LV: %d mid-wall tets, helix RMS error %.2f deg, depth RMS %.3f\n", n, rms, depth_rms);
  EXPECT_LT(rms, 5.0);
  EXPECT_LT(depth_rms, 0.05);
}

TEST(LdrbFibres, NeedsTheEndocardiumAndEpicardium) {
  const LvMesh lv = make_lv(3.0);
  SurfaceMap no_epi = lv.surfaces;
  no_epi.erase("epi");
  EXPECT_THROW(ldrb_fibres(lv.mesh, no_epi), InputError);
}

}  // namespace proheart
