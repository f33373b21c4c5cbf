// The image forces against analytic images: the normal search finds a spherical edge at its
// known radius (axis-aligned and oblique voxels), ignores an edge of the wrong polarity, and the
// time-continuous force field is the linear interpolation of the forces of the two frames
// around t, each a spring of the known stiffness toward the known boundary.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <random>

#include "core/error.h"
#include "mesh_fixtures.h"
#include "test_support.h"
#include "segmentation/image_forces.h"

namespace proheart {
namespace {

// A radial profile image: intensity(r) for r the distance to `centre` (world mm), on a grid of
// n^3 voxels of `spacing` mm, optionally rotated (oblique affine) about the grid's centre.
template <class Profile>
Image3<float> radial_image(int n, double spacing, const Vec3& centre, Profile&& profile, const Mat3& rot = Mat3::Identity()) {
  ImageGeometry g;
  g.dims = Vec3i::Constant(n);
  g.affine.setIdentity();
  g.affine.block<3, 3>(0, 0) = rot * (spacing * Mat3::Identity());
  const Vec3 mid = Vec3::Constant(0.5 * (n - 1));
  g.affine.block<3, 1>(0, 3) = centre - g.affine.block<3, 3>(0, 0) * mid;
  Image3<float> img(g);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) img(i, j, k) = static_cast<float>(profile((img.index_to_world(Vec3(i, j, k)) - centre).norm()));
  return img;
}

// A smooth step from a to b at radius R (an edge blurred by a Gaussian of 0.8 mm, as an
// acquisition's point-spread function blurs it): its gradient peaks exactly at R.
double step(double r, double R, double a, double b) { return a + (b - a) * 0.5 * (1 + std::erf((r - R) / (std::sqrt(2.0) * 0.8))); }

// Muscle (60) inside r = 20 mm, blood (200) up to 24 mm, background (15) beyond: two edges of
// opposite polarity along the radial direction.
double two_edges(double r) { return r < 22 ? step(r, 20, 60, 200) : step(r, 24, 200, 15); }

BoundaryCriteria criteria(int polarity, double inside, double outside) {
  BoundaryCriteria c;
  c.polarity = polarity;
  c.inside_intensity = inside;
  c.outside_intensity = outside;
  c.gradient_threshold = 5;  // intensity/mm; the edges give ~140 / (sqrt(2 pi) 1 mm) = 56
  c.probe_mm = 1.5;
  c.step_mm = 0.25;
  return c;
}

TEST(NormalSearch, FindsTheSphereAtItsRadiusAndRespectsPolarity) {
  const Vec3 centre(5, -3, 7);
  const PreparedFrame f = prepare_frame(radial_image(64, 1.0, centre, two_edges), 1.0, 0);
  for (const Vec3& dir : {Vec3(1, 0, 0), Vec3(0, 1, 1).normalized(), Vec3(-1, 2, -2).normalized()}) {
    const Vec3 p = centre + 21.5 * dir;  // 1.5 mm outside the 20 mm edge, 2.5 mm inside the 24 mm one
    // Rising edge (muscle -> blood, an endocardium's +1): the 20 mm sphere, behind the node.
    const BoundaryHit up = search_along_normal(f, p, dir, 6, criteria(+1, 60, 200));
    ASSERT_TRUE(up.found);
    EXPECT_NEAR(up.offset_mm, -1.5, 0.25) << dir.transpose();
    // Falling edge (-1, an epicardium's): the nearer rising edge is ignored, the 24 mm one found.
    const BoundaryHit down = search_along_normal(f, p, dir, 6, criteria(-1, 200, 15));
    ASSERT_TRUE(down.found);
    EXPECT_NEAR(down.offset_mm, 2.5, 0.25) << dir.transpose();
    // Out of range: nothing.
    EXPECT_FALSE(search_along_normal(f, p, dir, 1.0, criteria(-1, 200, 15)).found);
  }
}

TEST(NormalSearch, WrongPolarityEdgeAloneIsIgnored) {
  // One edge at 20 mm, bright inside (a SPECT-like myocardium on dark blood seen from the wrong side).
  const Vec3 centre(0, 0, 0);
  const PreparedFrame f = prepare_frame(radial_image(56, 1.0, centre, [](double r) { return step(r, 20, 200, 40); }), 1.0, 0);
  const Vec3 dir(0, 0, 1), p = centre + 18.0 * dir;
  EXPECT_FALSE(search_along_normal(f, p, dir, 8, criteria(+1, 40, 200)).found);  // expects dark -> bright
  const BoundaryHit h = search_along_normal(f, p, dir, 8, criteria(-1, 200, 40));
  ASSERT_TRUE(h.found);
  EXPECT_NEAR(h.offset_mm, 2.0, 0.25);
}

TEST(NormalSearch, ThinWallOuterBoundaryIsFoundNotTheInnerOne) {
  // Blood (190) inside r = 20 mm, a 3 mm wall (60), background (15) beyond, blurred by 1.5 mm:
  // along the outward normal both edges fall, and they merge into one gradient peak near the
  // inner edge. The epicardium's search (polarity -1, the wall's blurred intensity measured 2 mm
  // inside the outer surface, as ImageForceField measures it) must land on the outer edge.
  auto blurred = [](double r, double R, double a, double b) {
    return a + (b - a) * 0.5 * (1 + std::erf((r - R) / (std::sqrt(2.0) * 1.5)));
  };
  auto profile = [&](double r) { return r < 21.5 ? blurred(r, 20, 190, 60) : blurred(r, 23, 60, 15); };
  const Vec3 centre(0, 0, 0), dir(1, 0, 0);
  const PreparedFrame f = prepare_frame(radial_image(64, 1.0, centre, profile), 1.0, 0);
  float wall = 0, out = 0;
  ASSERT_TRUE(sample_intensity(f, centre + 21.0 * dir, wall));
  ASSERT_TRUE(sample_intensity(f, centre + 26.0 * dir, out));
  BoundaryCriteria c = criteria(-1, wall, out);
  c.probe_mm = 2.0;
  c.step_mm = 0.5;
  for (double r0 : {22.0, 23.0, 24.5}) {
    const BoundaryHit h = search_along_normal(f, centre + r0 * dir, dir, 6, c);
    ASSERT_TRUE(h.found) << r0;
    EXPECT_NEAR(r0 + h.offset_mm, 23.0, 1.0) << r0;
  }
}

TEST(NormalSearch, ObliqueVoxelsGiveTheSameRadius) {
  const Vec3 centre(-10, 4, 2);
  const Mat3 rot = Eigen::AngleAxisd(0.6, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const PreparedFrame f = prepare_frame(radial_image(48, 1.25, centre, two_edges, rot), 1.0, 0);
  for (const Vec3& dir : {Vec3(1, 0, 0), Vec3(0.3, -0.4, 0.866).normalized()}) {
    const BoundaryHit h = search_along_normal(f, centre + 17 * dir, dir, 6, criteria(+1, 60, 200));
    ASSERT_TRUE(h.found);
    EXPECT_NEAR(17 + h.offset_mm, 20.0, 0.25);
  }
}

TEST(NormalSearch, NonFiniteVoxelsAreAnInputError) {
  Image3<float> img(Vec3i(8, 8, 8), Vec3(1, 1, 1), 1.0f);
  img(3, 4, 5) = std::nanf("");
  const InputError e = test::input_error([&] { prepare_frame(img, 1.0, 0, "cine.nii.gz"); }, "NaN voxel");
  EXPECT_NE(std::string(e.what()).find("cine.nii.gz"), std::string::npos) << e.what();
  EXPECT_EQ(e.field(), "frame");
}

TEST(TimeInterpolation, BracketsAndWeights) {
  const std::vector<double> t{0, 100, 250};
  auto b = bracket_frames(t, 40);
  EXPECT_EQ(b.a, 0u);
  EXPECT_EQ(b.b, 1u);
  EXPECT_DOUBLE_EQ(b.w, 0.4);
  b = bracket_frames(t, 175);
  EXPECT_EQ(b.a, 1u);
  EXPECT_EQ(b.b, 2u);
  EXPECT_DOUBLE_EQ(b.w, 0.5);
  b = bracket_frames(t, 100);
  EXPECT_EQ(b.a, 1u);
  EXPECT_DOUBLE_EQ(b.w, 0.0);
  b = bracket_frames(t, -5);
  EXPECT_EQ(b.a, 0u);
  EXPECT_EQ(b.b, 0u);
  b = bracket_frames(t, 300);
  EXPECT_EQ(b.a, 2u);
  EXPECT_EQ(b.b, 2u);
}

// A cube of muscle [-10, 10]^3 mm meshed by a Kuhn grid, its boundary tagged "epi" (outward), in
// images whose bright cube has half-width w(frame): the force at a face-centre node is the spring
// k (w - 10) along the face's normal, and at t between the frames the interpolation.
struct CubeModel {
  TetMesh mesh;
  std::map<std::string, Triangles> surfaces;
};

CubeModel cube_model() {
  CubeModel c;
  c.mesh = test::kuhn_grid(Vec3i(10, 10, 10), [](int i, int j, int k) { return Vec3(2.0 * i - 10, 2.0 * j - 10, 2.0 * k - 10); });
  // Boundary faces: those of one tet only, oriented away from the tet's fourth vertex.
  std::map<std::array<int, 3>, std::pair<int, std::array<int, 4>>> faces;
  static const int fv[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  for (Eigen::Index t = 0; t < c.mesh.tet_count(); ++t)
    for (const auto& f : fv) {
      std::array<int, 3> key{c.mesh.tets(t, f[0]), c.mesh.tets(t, f[1]), c.mesh.tets(t, f[2])};
      std::sort(key.begin(), key.end());
      auto& e = faces[key];
      ++e.first;
      e.second = {c.mesh.tets(t, f[0]), c.mesh.tets(t, f[1]), c.mesh.tets(t, f[2]), 0};
    }
  std::vector<std::array<int, 3>> tris;
  for (const auto& [key, e] : faces)
    if (e.first == 1) tris.push_back({e.second[0], e.second[1], e.second[2]});
  Triangles T(static_cast<Eigen::Index>(tris.size()), 3);
  for (std::size_t i = 0; i < tris.size(); ++i) T.row(static_cast<Eigen::Index>(i)) << tris[i][0], tris[i][1], tris[i][2];
  c.surfaces["epi"] = T;
  return c;
}

Image3<float> cube_image(double half_width) {
  Image3<float> img(ImageGeometry::axis_aligned(Vec3i(48, 48, 48), Vec3(1, 1, 1), Vec3::Constant(-23.5)), 15.0f);
  for (int k = 0; k < 48; ++k)
    for (int j = 0; j < 48; ++j)
      for (int i = 0; i < 48; ++i)
        if ((img.index_to_world(Vec3(i, j, k)).cwiseAbs().array() < half_width).all()) img(i, j, k) = 60;
  return img;
}

TEST(TimeContinuousForceField, SpringTowardTheBoundaryInterpolatedInTime) {
  const CubeModel c = cube_model();
  // The outward orientation of the fixture: the +z face's normal points up.
  {
    const Points N = surface_normals(build_force_surface(c.mesh, c.surfaces, ImageForceParams{}, "cube"), c.mesh.points);
    double max_dot = -1;
    for (Eigen::Index i = 0; i < N.rows(); ++i) max_dot = std::max(max_dot, N(i, 2));
    EXPECT_NEAR(max_dot, 1.0, 1e-12);
  }
  ImageForceParams p;
  p.smoothing_sigma_mm = 1.0;
  p.smoothing_iterations = 0;
  p.min_search_range_mm = p.regions["epi"].search_range_mm;  // no shrinking: the same search each call
  p.stiffness_kPa_per_mm = 2.0;
  ImageForceField field(c.mesh, c.surfaces, {cube_image(12.5), cube_image(14.5)}, {0.0, 100.0}, p, "cube");
  EXPECT_EQ(field.intensities().polarity.at("epi"), -1);  // muscle 60 -> background 15
  EXPECT_NEAR(field.intensities().myocardium, 60, 1);
  // Node (5, 5, 10) of the grid: the centre of the +z face, at (0, 0, 10) mm; its area 4 mm^2.
  const int node = 5 + 11 * (5 + 11 * 10);
  ASSERT_NEAR(c.mesh.points(node, 2), 10.0, 1e-12);
  const double k = field.spring_stiffness()[node];
  EXPECT_NEAR(k, 2.0 * 4.0, 1e-9);
  const Eigen::VectorXd U = Eigen::VectorXd::Zero(3 * c.mesh.point_count());
  const Eigen::VectorXd F0 = field.load(0, U), F1 = field.load(100, U), Fm = field.load(30, U);
  // Frame 0: the edge half-way between the last voxel centre inside (11.5 mm) and the first
  // outside (12.5 mm), 2 mm above the node; frame 1 at 14 mm.
  EXPECT_NEAR(F0[3 * node + 2], k * 2.0, k * 0.1);
  EXPECT_NEAR(F1[3 * node + 2], k * 4.0, k * 0.1);
  EXPECT_NEAR(F0[3 * node + 0], 0, 1e-9);
  // At t = 30 ms: 0.7 F0 + 0.3 F1, everywhere.
  EXPECT_LT((Fm - (0.7 * F0 + 0.3 * F1)).cwiseAbs().maxCoeff(), 1e-9 * (1 + F1.cwiseAbs().maxCoeff()));
  EXPECT_GT(field.last_mean_confidence(), 0.5);
}

TEST(TimeContinuousForceField, BadInputs) {
  const CubeModel c = cube_model();
  // Frames of different grids.
  Image3<float> other = cube_image(12.5);
  Mat4 a = other.affine();
  a(0, 3) += 3;
  other.set_affine(a);
  test::expect_input_error([&] { ImageForceField(c.mesh, c.surfaces, {cube_image(12.5), other}, {0, 100}, {}, "seq.nii"); },
                           "seq.nii", "differs from frame 0");
  // A model outside the image.
  TetMesh far = c.mesh;
  far.points.col(0).array() += 500;
  test::expect_input_error([&] { ImageForceField(far, c.surfaces, {cube_image(12.5), cube_image(13)}, {0, 100}, {}, "seq.nii"); },
                           "seq.nii", "inside the image");
  // No tagged surface.
  test::expect_input_error([&] { ImageForceField(c.mesh, {}, {cube_image(12.5), cube_image(13)}, {0, 100}, {}, "seq.nii"); },
                           "seq.nii", "no enabled image-force region");
  // Parameters.
  ImageForceParams p;
  test::expect_input_error([&] { image_force_params_from_json(nlohmann::json::parse(R"({"regions": {"lv_endo": {"polarity": 2}}})"), p, "regions.json"); },
                           "regions.json", "regions.lv_endo.polarity");
  test::expect_input_error([&] { image_force_params_from_json(nlohmann::json::parse(R"({"stifness": 3})"), p, "regions.json"); },
                           "regions.json", "stifness");
}

TEST(TimeContinuousForceField, AllNoiseImageGivesWeakBoundedForces) {
  const CubeModel c = cube_model();
  // Pure noise: the region's contrast on frame 0 is far below the noise (the medians of two
  // samples of one distribution differ by ~sigma / sqrt(n)), so the region gets no force (stated
  // by the confidence), and every force stays a spring of at most max_distance_mm.
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(100.0f, 20.0f);
  auto noisy = [&] {
    Image3<float> img = cube_image(12.5);
    for (std::size_t i = 0; i < img.size(); ++i) img[i] = noise(rng);
    return img;
  };
  ImageForceParams p;
  ImageForceField field(c.mesh, c.surfaces, {noisy(), noisy()}, {0, 100}, p, "noise");
  const Eigen::VectorXd F = field.load(50, Eigen::VectorXd::Zero(3 * c.mesh.point_count()));
  for (Eigen::Index i = 0; i < c.mesh.point_count(); ++i)
    EXPECT_LE(Vec3(F[3 * i], F[3 * i + 1], F[3 * i + 2]).norm(), field.spring_stiffness()[i] * p.max_distance_mm + 1e-9);
  std::printf("pure noise: contrast to noise %.3f\n", field.intensities().contrast_to_noise.at("epi"));
  EXPECT_LT(field.intensities().contrast_to_noise.at("epi"), 0.5);
  EXPECT_LT(field.intensities().contrast_to_noise.at("epi"), p.min_contrast_to_noise);
  EXPECT_EQ(field.last_mean_confidence(), 0.0);
}

}  // namespace
}  // namespace proheart
