// Atlas alignment, atlas labelling and fibres from a vector image, against the phantom's atlas
// (lib/phantom/phantom_atlas.h): a mesh of the atlas's own myocardium moved by a known
// transform must be aligned back within a voxel, get back the atlas's zone volumes, and get
// back the known fibre field.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>

#include "anatomy/atlas.h"
#include "anatomy/atlas_alignment.h"
#include "anatomy/fibres.h"
#include "phantom/phantom.h"
#include "phantom/phantom_atlas.h"
#include "phantom/phantom_render.h"
#include "tetmesh/voxel_tets.h"

namespace proheart {
namespace {


AffineMap similarity(double angle_deg, const Vec3& axis, double scale, const Vec3& t) {
  AffineMap T;
  T.A = scale * Eigen::AngleAxisd(angle_deg * kPi / 180, axis.normalized()).toRotationMatrix();
  T.b = t;
  return T;
}

TetMesh transformed(TetMesh m, const AffineMap& T) {
  for (Eigen::Index i = 0; i < m.point_count(); ++i) m.points.row(i) = T(m.points.row(i).transpose()).transpose();
  return m;
}

double max_point_error(const TetMesh& mesh, const AffineMap& found, const AffineMap& truth) {
  double e = 0;
  for (Eigen::Index i = 0; i < mesh.point_count(); ++i) {
    const Vec3 p = mesh.points.row(i).transpose();
    e = std::max(e, (found(p) - truth(p)).norm());
  }
  return e;
}

double axial_angle_deg(const Vec3& a, const Vec3& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180 / kPi;
}

struct AtlasFixture : ::testing::Test {
  static void SetUpTestSuite() {
    ph_ = new Phantom();
    zones_ = new Labels3(render_phantom_atlas_zones(*ph_, phantom_default_geometry(*ph_, Vec3::Constant(2.0), 6)));
    mesh_ = new TetMesh(tet_mesh_from_voxels(atlas_myocardium(*zones_)));
  }
  static void TearDownTestSuite() {
    delete ph_;
    delete zones_;
    delete mesh_;
  }
  static Phantom* ph_;
  static Labels3* zones_;
  static TetMesh* mesh_;  // made from the atlas itself: its myocardium voxels as tets
};
Phantom* AtlasFixture::ph_ = nullptr;
Labels3* AtlasFixture::zones_ = nullptr;
TetMesh* AtlasFixture::mesh_ = nullptr;

TEST(AtlasFits, SimilarityAndAffineFitsAreExactOnExactPairs) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-50, 50), uw(0.1, 2);
  Points x(40, 3), y(40, 3), z(40, 3);
  Eigen::VectorXd w(40);
  const AffineMap S = similarity(137, Vec3(1, -2, 0.5), 0.8, Vec3(3, -40, 12));
  AffineMap G;
  G.A << 1.1, 0.2, -0.1, 0.05, 0.9, 0.3, -0.2, 0.1, 1.3;
  G.b = Vec3(-5, 7, 2);
  for (int i = 0; i < 40; ++i) {
    const Vec3 p(u(rng), u(rng), u(rng));
    x.row(i) = p.transpose();
    y.row(i) = S(p).transpose();
    z.row(i) = G(p).transpose();
    w[i] = uw(rng);
  }
  const AffineMap s = fit_similarity(x, y, w), g = fit_affine(x, z, w);
  EXPECT_LT((s.A - S.A).norm(), 1e-10);
  EXPECT_LT((s.b - S.b).norm(), 1e-8);
  EXPECT_NEAR(s.scale(), 0.8, 1e-12);
  EXPECT_LT((g.A - G.A).norm(), 1e-10);
  EXPECT_LT((g.b - G.b).norm(), 1e-8);
  EXPECT_LT((S.inverse().matrix() * S.matrix() - Mat4::Identity()).norm(), 1e-12);
}

TEST_F(AtlasFixture, AMeshMovedByAKnownRigidScaleTransformIsAlignedBackWithinAVoxel) {
  // Among them a half turn about an oblique axis: the moments' sign candidates must find it.
  for (const AffineMap& T0 : {similarity(25, Vec3(1, 2, 3), 1.15, Vec3(12, -7, 20)),
                              similarity(160, Vec3(-1, 0.5, 0.2), 0.85, Vec3(-30, 4, 9))}) {
    const TetMesh moved = transformed(*mesh_, T0);
    const AtlasAlignment a = align_atlas_to_mesh(moved, atlas_myocardium(*zones_));
    const double err = max_point_error(moved, a.mesh_to_atlas, T0.inverse());
    EXPECT_LT(err, 2.0) << "atlas voxel 2 mm; alignment " << a.to_json().dump();
    std::cout << "rigid+scale: max point error " << err << " mm, scale " << a.mesh_to_atlas.scale() << " (truth "
              << 1 / T0.scale() << "), " << a.candidates << " candidates\n";
    EXPECT_GT(a.kept_fraction, 0.9);
  }
}

TEST_F(AtlasFixture, AffineAlignmentRecoversAnAnisotropicScaling) {
  AffineMap T0 = similarity(-20, Vec3(0.3, 1, -0.4), 1.0, Vec3(5, 15, -10));
  T0.A = T0.A * Vec3(1.12, 0.92, 1.06).asDiagonal();
  const TetMesh moved = transformed(*mesh_, T0);
  AlignParams p;
  p.method = AlignMethod::affine;
  const AtlasAlignment affine = align_atlas_to_mesh(moved, atlas_myocardium(*zones_), p);
  const double err_affine = max_point_error(moved, affine.mesh_to_atlas, T0.inverse());
  EXPECT_LT(err_affine, 2.0) << affine.to_json().dump();
  std::cout << "affine: max point error " << err_affine << " mm\n";
  const AtlasAlignment rigid = align_atlas_to_mesh(moved, atlas_myocardium(*zones_));
  EXPECT_GT(max_point_error(moved, rigid.mesh_to_atlas, T0.inverse()), 2 * err_affine);
}

TEST_F(AtlasFixture, AMeshOfTheAtlasGetsBackItsZoneVolumes) {
  const AffineMap T0 = similarity(25, Vec3(1, 2, 3), 1.15, Vec3(12, -7, 20));
  const TetMesh moved = transformed(*mesh_, T0);
  const AtlasAlignment a = align_atlas_to_mesh(moved, atlas_myocardium(*zones_));
  const AtlasLabelling lab = label_tets_from_atlas(moved, *zones_, a.mesh_to_atlas);
  ASSERT_EQ(lab.labels.size(), static_cast<std::size_t>(moved.tet_count()));
  EXPECT_EQ(lab.unlabelled, 0u);
  EXPECT_EQ(lab.by_vote + lab.by_centroid + lab.by_nearest, lab.labels.size());
  const double s3 = std::pow(1.15, 3);
  for (const auto& [zone, atlas_ml] : atlas_zone_volumes_ml(*zones_)) {
    ASSERT_TRUE(lab.zone_volume_ml.count(zone)) << atlas_zone_name(zone);
    EXPECT_NEAR(lab.zone_volume_ml.at(zone) / s3, atlas_ml, 0.05 * atlas_ml) << atlas_zone_name(zone);
  }
  // And against the phantom's own zones at the tets' centroids (mapped back exactly).
  const AffineMap back = T0.inverse();
  std::size_t agree = 0;
  for (Eigen::Index t = 0; t < moved.tet_count(); ++t) {
    Vec3 c = Vec3::Zero();
    for (int k = 0; k < 4; ++k) c += moved.points.row(moved.tets(t, k)).transpose() / 4;
    agree += phantom_atlas_zone(*ph_, back(c)) == lab.labels[static_cast<std::size_t>(t)];
  }
  EXPECT_GT(static_cast<double>(agree) / moved.tet_count(), 0.9);
  std::cout << "zones: " << 100.0 * agree / moved.tet_count() << "% of tets agree with the phantom's zone\n";
}

TEST_F(AtlasFixture, FibresFromAVectorImageMapBackWithinFiveDegrees) {
  // The known field rendered at 1.5 mm, the mesh moved by T0: the mapped fibre of a tet must be
  // the field at the tet's centroid carried by T0's rotation.
  const VectorImage3 field = render_phantom_fibres(*ph_, phantom_default_geometry(*ph_, Vec3::Constant(1.5), 4));
  const AffineMap T0 = similarity(25, Vec3(1, 2, 3), 1.15, Vec3(12, -7, 20));
  const TetMesh moved = transformed(*mesh_, T0);
  const AtlasAlignment a = align_atlas_to_mesh(moved, vector_support(field));
  const VectorFibres vf = map_vector_fibres(moved, field, a.mesh_to_atlas);
  ASSERT_EQ(vf.fibres.rows(), moved.tet_count());
  const AffineMap back = T0.inverse();
  const Mat3 R0 = T0.A / T0.scale();
  std::vector<double> err;
  for (Eigen::Index t = 0; t < moved.tet_count(); ++t) {
    const Vec3 f = vf.fibres.row(t).transpose();
    ASSERT_TRUE(f.allFinite());
    ASSERT_NEAR(f.norm(), 1, 1e-9);
    Vec3 c = Vec3::Zero();
    for (int k = 0; k < 4; ++k) c += moved.points.row(moved.tets(t, k)).transpose() / 4;
    const Vec3 X = ph_->to_local(back(c));
    bool rv_wall = false;
    if (ph_->label_ed_local(X, &rv_wall) != kPhantomMyocardium || rv_wall) continue;
    // The LV free wall's inner part of the wall, away from the apex, the base and the RV.
    const double s = phantom_transmural_depth(*ph_, X, false);
    if (s < 0.2 || s > 0.8 || X.head<2>().norm() < 10 || X.z() > ph_->base_level_mm() - 3 || X.x() > 0) continue;
    err.push_back(axial_angle_deg(f, R0 * phantom_fibre(*ph_, back(c))));
  }
  ASSERT_GT(err.size(), 500u);
  std::sort(err.begin(), err.end());
  const double p95 = err[err.size() * 95 / 100];
  EXPECT_LT(p95, 5.0) << "median " << err[err.size() / 2] << ", max " << err.back();
  std::cout << "vector fibres: " << err.size() << " tets, angle error median " << err[err.size() / 2] << " deg, 95% "
            << p95 << ", max " << err.back() << "\n";
  EXPECT_GT(vf.mean_coherence, 0.5);
}

TEST_F(AtlasFixture, AnAtlasThatDoesNotOverlapTheMeshIsRefused) {
  const TetMesh far = transformed(*mesh_, similarity(0, Vec3::UnitZ(), 1, Vec3(500, 0, 0)));
  try {
    label_tets_from_atlas(far, *zones_, AffineMap{}, {}, "atlas.nii.gz");  // not aligned: no overlap
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "atlas.nii.gz");
    EXPECT_EQ(e.field(), "overlap");
  }
  try {
    align_atlas_to_mesh(*mesh_, zones_->like<std::uint8_t>(0), {}, "empty.nii.gz");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "zones");
  }
}

TEST_F(AtlasFixture, ZeroVectorsWhereTheMeshIsAreRefused) {
  VectorImage3 field = render_phantom_fibres(*ph_, phantom_default_geometry(*ph_, Vec3::Constant(3.0), 4));
  // Zero vectors over the basal half of the image: the basal tets have no fibre to take.
  for (int k = field.nz() / 2; k < field.nz(); ++k)
    for (int j = 0; j < field.ny(); ++j)
      for (int i = 0; i < field.nx(); ++i) field(i, j, k).setZero();
  try {
    map_vector_fibres(*mesh_, field, AffineMap{}, {}, "dti.nii.gz");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "dti.nii.gz");
    EXPECT_EQ(e.field(), "vectors");
    EXPECT_NE(std::string(e.what()).find("zero"), std::string::npos) << e.what();
  }
  field.fill(Eigen::Vector3f(std::nanf(""), 0, 0));
  EXPECT_THROW(map_vector_fibres(*mesh_, field, AffineMap{}), InputError);
}

}  // namespace
}  // namespace proheart
