// Surface tags, LV axes and AHA segments on voxel meshes of an analytic biventricular shape.
// A voxel mesh's boundary lies exactly on voxel faces, so the expected tags are known voxel by
// voxel; the analytic shape gives the axes and the segment volumes.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <set>

#include "aha_volumes.h"
#include "anatomy/aha.h"
#include "anatomy/lv_axes.h"
#include "anatomy/surface_tags.h"
#include "tetmesh/quality.h"
#include "tetmesh/voxel_tets.h"

namespace proheart {
namespace {


// LV: confocal-free ellipsoids about the z axis, apex at -z, cut at z = base_z.
struct Shape {
  double a_endo = 25, c_endo = 45, a_epi = 35, c_epi = 55, base_z = 15;
  bool rv = true;
  int label(const Vec3& p) const {
    if (p.z() > base_z) return 0;
    const auto in = [&](double a, double c, const Vec3& q) {
      return (q.x() * q.x() + q.y() * q.y()) / (a * a) + q.z() * q.z() / (c * c) < 1;
    };
    const bool lv_epi = in(a_epi, c_epi, p);
    if (in(a_endo, c_endo, p)) return 2;
    if (lv_epi) return 1;
    if (!rv) return 0;
    // RV: a crescent outside the LV epicardium on the +x side.
    const Vec3 q = p - Vec3(15, 0, -5);
    const auto inside_e = [&](double ax, double ay, double az) {
      return q.x() * q.x() / (ax * ax) + q.y() * q.y() / (ay * ay) + q.z() * q.z() / (az * az) < 1;
    };
    if (inside_e(38, 32, 42)) return 3;
    if (inside_e(42, 36, 46)) return 1;
    return 0;
  }
};

Labels3 render(const Shape& s, double h) {
  const Vec3 lo(-45, -45, -62), hi(65, 45, 20);
  const Vec3i dims = ((hi - lo) / h).array().ceil().cast<int>();
  Labels3 L(ImageGeometry::axis_aligned(dims, Vec3::Constant(h), lo));
  for (int k = 0; k < dims.z(); ++k)
    for (int j = 0; j < dims.y(); ++j)
      for (int i = 0; i < dims.x(); ++i) L(i, j, k) = s.label(L.index_to_world(Vec3(i, j, k)));
  return L;
}

Mask3 myocardium(const Labels3& L) {
  Mask3 m = L.like<std::uint8_t>();
  for (std::size_t n = 0; n < L.size(); ++n) m[n] = L[n] == 1;
  return m;
}

double deg_between(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / kPi;
}

}  // namespace

TEST(SurfaceTags, FromLabelsMatchTheVoxelFacesTheyFace) {
  const Shape shape;
  const Labels3 L = render(shape, 2.0);
  const TetMesh mesh = tet_mesh_from_voxels(myocardium(L));
  SurfaceTagParams p;
  p.base_band_mm = 1.0;
  const SurfaceMap s = tag_surfaces_from_labels(mesh, L, p);
  ASSERT_TRUE(s.count("lv_endo") && s.count("rv_endo") && s.count("epi") && s.count("base"));

  // Expected: two triangles per voxel face between myocardium and each neighbour class.
  long lv = 0, rv = 0, bg = 0, top = 0;
  int kmax = 0;
  for (int k = 0; k < L.nz(); ++k)
    for (int j = 0; j < L.ny(); ++j)
      for (int i = 0; i < L.nx(); ++i)
        if (L(i, j, k) == 1) kmax = std::max(kmax, k);
  for (int k = 0; k < L.nz(); ++k)
    for (int j = 0; j < L.ny(); ++j)
      for (int i = 0; i < L.nx(); ++i) {
        if (L(i, j, k) != 1) continue;
        const int nb[6][3] = {{i - 1, j, k}, {i + 1, j, k}, {i, j - 1, k}, {i, j + 1, k}, {i, j, k - 1}, {i, j, k + 1}};
        for (int n = 0; n < 6; ++n) {
          const int l = L.inside(nb[n][0], nb[n][1], nb[n][2]) ? L(nb[n][0], nb[n][1], nb[n][2]) : 0;
          if (l == 2) lv += 2;
          if (l == 3) rv += 2;
          if (l == 0) bg += 2;
          if (l == 0 && n == 5 && k == kmax) top += 2;
        }
      }
  EXPECT_EQ(s.at("lv_endo").rows(), lv);
  EXPECT_EQ(s.at("rv_endo").rows(), rv);
  EXPECT_EQ(s.at("epi").rows() + s.at("base").rows(), bg);
  EXPECT_EQ(s.at("base").rows(), top);
}

TEST(SurfaceTags, FromGeometryAgreesWithLabels) {
  const Shape shape;
  const Labels3 L = render(shape, 2.0);
  const TetMesh mesh = tet_mesh_from_voxels(myocardium(L));
  SurfaceTagParams p;
  p.base_band_mm = 1.0;
  const SurfaceMap truth = tag_surfaces_from_labels(mesh, L, p);
  GeometryTagParams g;
  g.base_band_mm = 1.0;
  const SurfaceMap s = tag_surfaces_from_geometry(mesh, g);
  ASSERT_TRUE(s.count("lv_endo") && s.count("rv_endo"));
  // Ray casting is a heuristic: on this voxel staircase, whose normals are grid axes, it misses
  // the endocardial triangles whose rays all escape through the open base. Measure its recall
  // and precision against the label-image tags.
  auto rows_of = [](const Triangles& T) {
    std::set<std::array<int, 3>> r;
    for (Eigen::Index i = 0; i < T.rows(); ++i) r.insert({T(i, 0), T(i, 1), T(i, 2)});
    return r;
  };
  for (const char* name : {"lv_endo", "rv_endo"}) {
    const auto a = rows_of(s.at(name)), b = rows_of(truth.at(name));
    std::size_t both = 0;
    for (const auto& t : a) both += b.count(t);
    const double recall = double(both) / b.size(), precision = double(both) / a.size();
    std::printf("%s from geometry: recall %.3f, precision %.3f\n", name, recall, precision);
    EXPECT_GT(recall, 0.93) << name;
    EXPECT_GT(precision, 0.97) << name;
  }
}

TEST(SurfaceTags, NoLvCavityIsAClearError) {
  Shape shape;
  Labels3 L = render(shape, 3.0);
  for (auto& v : L.voxels())
    if (v == 2) v = 1;  // the cavity filled with myocardium
  const TetMesh mesh = tet_mesh_from_voxels(myocardium(L));
  try {
    tag_surfaces_from_labels(mesh, L);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "lv_endo");
  }
}

TEST(LvAxes, RecoverTheAnalyticAxisApexBaseAndRv) {
  const Shape shape;
  const Labels3 L = render(shape, 1.5);
  const TetMesh mesh = tet_mesh_from_voxels(myocardium(L));
  const SurfaceMap s = tag_surfaces_from_labels(mesh, L);
  for (AxisMethod m : {AxisMethod::inertia, AxisMethod::base_apex}) {
    const LvAxes ax = compute_lv_axes(mesh.points, s, m);
    EXPECT_LT(deg_between(ax.axis, Vec3(0, 0, -1)), 2.0);
    EXPECT_NEAR(ax.base_center.z(), shape.base_z, 1.5);
    EXPECT_LT(ax.base_center.head<2>().norm(), 1.5);
    EXPECT_NEAR(ax.apex_epi.z(), -shape.c_epi, 1.5);
    EXPECT_NEAR(ax.apex_endo.z(), -shape.c_endo, 1.5);
    EXPECT_NEAR(ax.length_mm, shape.base_z + shape.c_epi, 2.0);
    ASSERT_TRUE(ax.has_rv);
    EXPECT_LT(deg_between(ax.rv_direction, Vec3(1, 0, 0)), 5.0);
    EXPECT_LT(deg_between(ax.anterior, Vec3(0, 1, 0)), 5.0);  // rv x axis = x x (-z) = +y
    ASSERT_TRUE(ax.has_insertions);
    EXPECT_GT(ax.anterior_insertion.y(), 10);
    EXPECT_LT(ax.inferior_insertion.y(), -10);
    // Angles increase counter-clockwise seen from the apex, from the anterior insertion to the septum.
    EXPECT_NEAR(ax.angle_deg(ax.anterior_insertion), 0.0, 1e-6);
    const double septum = ax.angle_deg(ax.base_center + Vec3(0, 0, -20) + 10 * Vec3::UnitX());
    EXPECT_GT(septum, 10);
    EXPECT_LT(septum, ax.angle_deg(ax.inferior_insertion));
  }
}

TEST(Aha, SegmentOfFollowsTheBullseye) {
  // Standard insertions (inferior at 120 degrees): basal septum 2-3, free wall 4,5,6,1.
  EXPECT_EQ(aha_segment_of(0.1, 30, 120), 2);
  EXPECT_EQ(aha_segment_of(0.1, 90, 120), 3);
  EXPECT_EQ(aha_segment_of(0.1, 150, 120), 4);
  EXPECT_EQ(aha_segment_of(0.1, 210, 120), 5);
  EXPECT_EQ(aha_segment_of(0.1, 270, 120), 6);
  EXPECT_EQ(aha_segment_of(0.1, 330, 120), 1);
  EXPECT_EQ(aha_segment_of(0.5, 330, 120), 7);
  EXPECT_EQ(aha_segment_of(0.5, 30, 120), 8);
  EXPECT_EQ(aha_segment_of(0.8, 60, 120), 14);   // apical septal, centred on the septum
  EXPECT_EQ(aha_segment_of(0.8, 150, 120), 15);  // apical inferior
  EXPECT_EQ(aha_segment_of(0.8, 240, 120), 16);  // apical lateral
  EXPECT_EQ(aha_segment_of(0.8, 330, 120), 13);  // apical anterior
  EXPECT_EQ(aha_segment_of(1.2, 10, 120), 17);
}

TEST(Aha, SegmentVolumesOfAnLvShellMatchTheAnalyticVolumes) {
  Shape shape;
  shape.rv = false;
  const double h = 1.5;
  const Labels3 L = render(shape, h);
  const TetMesh mesh = tet_mesh_from_voxels(myocardium(L));
  const SurfaceMap s = tag_surfaces_from_labels(mesh, L);
  const LvAxes ax = compute_lv_axes(mesh.points, s);
  const std::vector<int> seg = aha_segments(mesh, s, ax);

  const std::vector<double> vol = test::segment_volumes(mesh, seg);
  EXPECT_EQ(vol[0], 0.0);  // no RV: every tet is LV
  // Analytic levels: base at z = 15, endocardial apex at z = -45, thirds of 60 mm.
  const double zb = shape.base_z, za = -shape.c_endo, third = (zb - za) / 3;
  auto shell = [&](double z1, double z2) {
    return test::ellipsoid_slab(shape.a_epi, shape.c_epi, z1, z2) - test::ellipsoid_slab(shape.a_endo, shape.c_endo, z1, z2);
  };
  const double basal = shell(zb - third, zb), mid = shell(zb - 2 * third, zb - third),
               apical = shell(za, zb - 2 * third), cap = test::ellipsoid_slab(shape.a_epi, shape.c_epi, -shape.c_epi, za);
  for (int k = 1; k <= 6; ++k) EXPECT_NEAR(vol[k], basal / 6, 0.04 * basal / 6) << "segment " << k;
  for (int k = 7; k <= 12; ++k) EXPECT_NEAR(vol[k], mid / 6, 0.04 * mid / 6) << "segment " << k;
  for (int k = 13; k <= 16; ++k) EXPECT_NEAR(vol[k], apical / 4, 0.05 * apical / 4) << "segment " << k;
  EXPECT_NEAR(vol[17], cap, 0.12 * cap);
}

}  // namespace proheart
