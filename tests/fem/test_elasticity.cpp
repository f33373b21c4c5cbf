// P1 elasticity against truths: the Lamé and Bond algebra of the transversely isotropic law,
// the patch test, the six rigid modes of K, uniform stress states along and across a rotated
// fibre, active stress on a free bar, scale and rotation invariance, corotation under finite
// rotations, Lamé's thick-walled sphere under internal pressure (convergence with h on CGAL
// meshes) and a beam twisted by 90 degrees (linear against corotational).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "analytic_surfaces.h"
#include "mesh_fixtures.h"
#include "core/error.h"
#include "fem/elasticity.h"
#include "fem/sparse_solver.h"
#include "tetmesh/quality.h"
#include "tetmesh/structured.h"
#include "tetmesh/tetrahedralize.h"

namespace proheart {
namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;

// Box mesh with its interior nodes moved at random by up to `jitter` cells (an irregular mesh
// whose boundary stays the box).
TetMesh jittered_box(const Vec3i& cells, const Vec3& size, double jitter, unsigned seed = 1,
                     const Vec3& origin = Vec3::Zero()) {
  StructuredBoxParams p;
  p.origin = origin;
  p.cells = cells;
  p.spacing = size.cwiseQuotient(cells.cast<double>());
  TetMesh m = structured_box(p);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-jitter, jitter);
  for (Eigen::Index i = 0; i < m.point_count(); ++i) {
    const Vec3 x = m.points.row(i).transpose() - origin;
    bool boundary = false;
    for (int a = 0; a < 3; ++a)
      boundary |= std::abs(x[a]) < 1e-9 || std::abs(x[a] - size[a]) < 1e-9;
    if (!boundary)
      for (int a = 0; a < 3; ++a) m.points(i, a) += U(rng) * p.spacing[a];
  }
  return m;
}

using test::constant_fibres;

Points random_fibres(Eigen::Index m, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N;
  Points F(m, 3);
  for (Eigen::Index t = 0; t < m; ++t) F.row(t) = Vec3(N(rng), N(rng), N(rng)).normalized().transpose();
  return F;
}

Mat3 rotation(const Vec3& axis, double angle) { return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix(); }

TransverselyIsotropicMaterial aniso() {
  TransverselyIsotropicMaterial m;  // the defaults, with a distinct fibre shear modulus
  m.E_along_kPa = 60;
  m.E_across_kPa = 30;
  m.nu_along = 0.4;
  m.nu_across = 0.35;
  m.G_along_kPa = 14;
  return m;
}

// Strain (3 by 3) of tet t under u.
Mat3 tet_strain(const TetMesh& mesh, const P1Geometry& geo, const Eigen::VectorXd& u, Eigen::Index t) {
  Mat3 H = Mat3::Zero();
  for (int i = 0; i < 4; ++i) H += u.segment<3>(3 * mesh.tets(t, i)) * geo.grad[t].row(i);
  return 0.5 * (H + H.transpose());
}

// Dirichlet reduction: dofs with fixed[d] keep value[d]; the others are solved for.
struct Dirichlet {
  std::vector<Eigen::Index> index;  // 3N -> free index or -1
  Eigen::Index nf = 0;
  explicit Dirichlet(const std::vector<char>& fixed) : index(fixed.size(), -1) {
    for (std::size_t i = 0; i < fixed.size(); ++i)
      if (!fixed[i]) index[i] = nf++;
  }
  SparseMatrix reduce(const SparseMatrix& K) const {
    std::vector<Eigen::Triplet<double>> trip;
    for (Eigen::Index c = 0; c < K.outerSize(); ++c)
      for (SparseMatrix::InnerIterator it(K, c); it; ++it)
        if (index[it.row()] >= 0 && index[c] >= 0) trip.emplace_back(index[it.row()], index[c], it.value());
    SparseMatrix A(nf, nf);
    A.setFromTriplets(trip.begin(), trip.end());
    return A;
  }
  Eigen::VectorXd gather(const Eigen::VectorXd& v) const {
    Eigen::VectorXd r(nf);
    for (std::size_t i = 0; i < index.size(); ++i)
      if (index[i] >= 0) r[index[i]] = v[static_cast<Eigen::Index>(i)];
    return r;
  }
  void scatter(const Eigen::VectorXd& r, Eigen::VectorXd& v) const {
    for (std::size_t i = 0; i < index.size(); ++i)
      if (index[i] >= 0) v[static_cast<Eigen::Index>(i)] = r[index[i]];
  }
  // Linear solve: K u = F with the fixed values of u0.
  Eigen::VectorXd solve(const SparseMatrix& K, const Eigen::VectorXd& F, const Eigen::VectorXd& u0) const {
    Eigen::VectorXd ufix = u0;
    scatter(Eigen::VectorXd::Zero(nf), ufix);
    const Eigen::VectorXd rhs = gather(F - K * ufix);
    const SparseSpdSolver solver(reduce(K));
    Eigen::VectorXd u = ufix;
    scatter(solver.solve(rhs), u);
    return u;
  }
};

// ------------------------------------------------------------------------------------ material

TEST(ElasticityMaterial, IsotropicIsLame) {
  const double E = 25, nu = 0.3;
  const Mat6 C = elasticity_matrix_fibre_frame(isotropic_material(E, nu));
  const double lambda = E * nu / ((1 + nu) * (1 - 2 * nu)), mu = E / (2 * (1 + nu));
  Mat6 T = Mat6::Zero();
  T.topLeftCorner<3, 3>().setConstant(lambda);
  T.topLeftCorner<3, 3>().diagonal().array() += 2 * mu;
  T.bottomRightCorner<3, 3>().diagonal().setConstant(mu);
  EXPECT_LT((C - T).norm(), 1e-12 * T.norm());
  // Isotropic: any fibre gives the same world matrix.
  EXPECT_LT((elasticity_matrix_world(C, Vec3(1, 2, 3).normalized()) - T).norm(), 1e-12 * T.norm());
}

TEST(ElasticityMaterial, ComplianceHoldsTheEngineeringConstants) {
  const auto m = aniso();
  const Mat6 S = elasticity_matrix_fibre_frame(m).inverse();
  EXPECT_NEAR(S(0, 0), 1 / m.E_along_kPa, 1e-14);
  EXPECT_NEAR(S(1, 1), 1 / m.E_across_kPa, 1e-14);
  EXPECT_NEAR(S(2, 2), 1 / m.E_across_kPa, 1e-14);
  EXPECT_NEAR(S(0, 1), -m.nu_along / m.E_along_kPa, 1e-14);
  EXPECT_NEAR(S(0, 2), -m.nu_along / m.E_along_kPa, 1e-14);
  EXPECT_NEAR(S(1, 2), -m.nu_across / m.E_across_kPa, 1e-14);
  EXPECT_NEAR(S(3, 3), 2 * (1 + m.nu_across) / m.E_across_kPa, 1e-13);
  EXPECT_NEAR(S(4, 4), 1 / m.G_along_kPa, 1e-13);
  EXPECT_NEAR(S(5, 5), 1 / m.G_along_kPa, 1e-13);
  // G_along <= 0 means the transverse plane's isotropic shear modulus.
  auto d = m;
  d.G_along_kPa = 0;
  EXPECT_NEAR(elasticity_matrix_fibre_frame(d)(5, 5), m.E_across_kPa / (2 * (1 + m.nu_across)), 1e-12);
}

TEST(ElasticityMaterial, ImpossibleMaterialsNameTheirField) {
  auto field_of = [](const TransverselyIsotropicMaterial& m) {
    try {
      elasticity_matrix_fibre_frame(m, "scene.json");
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "scene.json");
      return e.field();
    }
    return std::string("none");
  };
  auto m = aniso();
  m.E_along_kPa = 0;
  EXPECT_EQ(field_of(m), "E_along_kPa");
  m = aniso();
  m.E_across_kPa = -3;
  EXPECT_EQ(field_of(m), "E_across_kPa");
  m = aniso();
  m.nu_across = 1.0;
  EXPECT_EQ(field_of(m), "nu_across");
  m = aniso();
  m.nu_along = 0.9;  // 1 - nu_across - 2 nu_along^2 E_across / E_along = 0.65 - 0.81 < 0
  EXPECT_EQ(field_of(m), "nu_along");
  m = aniso();
  m.nu_along = std::nan("");
  EXPECT_EQ(field_of(m), "nu_along");
  EXPECT_EQ(field_of(aniso()), "none");
  EXPECT_EQ(field_of(TransverselyIsotropicMaterial{}), "none");  // the defaults are stable
}

// C_ijkl from Voigt (engineering shear: the Voigt C is the tensor's component table).
double tensor(const Mat6& C, int i, int j, int k, int l) {
  auto v = [](int a, int b) { return a == b ? a : 6 - a - b; };  // (1,2) 3, (0,2) 4, (0,1) 5
  return C(v(i, j), v(k, l));
}

TEST(ElasticityMaterial, WorldMatrixIsTheTensorRotationWhateverTheTransverseAxes) {
  const Mat6 Cf = elasticity_matrix_fibre_frame(aniso());
  const Vec3 f = Vec3(0.3, -0.8, 0.52).normalized();
  const Mat6 Cw = elasticity_matrix_world(Cf, f);
  // Any (s, n) completing f: rotate a completion about f.
  const Vec3 s0 = f.unitOrthogonal();
  for (double angle : {0.0, 0.4, 1.3, 2.9, -2.0}) {
    Mat3 Q;
    Q.col(0) = f;
    Q.col(1) = rotation(f, angle) * s0;
    Q.col(2) = f.cross(Vec3(Q.col(1)));
    const Mat6 Cq = elasticity_matrix_rotated(Cf, Q);
    EXPECT_LT((Cq - Cw).norm(), 1e-12 * Cw.norm()) << "angle " << angle;
    // Independent truth: C'_pqrs = Q_pi Q_qj Q_rk Q_sl C_ijkl.
    const int vi[6][2] = {{0, 0}, {1, 1}, {2, 2}, {1, 2}, {0, 2}, {0, 1}};
    for (int I = 0; I < 6; ++I)
      for (int J = 0; J < 6; ++J) {
        double c = 0;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k)
              for (int l = 0; l < 3; ++l)
                c += Q(vi[I][0], i) * Q(vi[I][1], j) * Q(vi[J][0], k) * Q(vi[J][1], l) * tensor(Cf, i, j, k, l);
        EXPECT_NEAR(Cq(I, J), c, 1e-11 * Cw.norm());
      }
  }
}

Vec6 voigt_stress(const Mat3& s) { return (Vec6() << s(0, 0), s(1, 1), s(2, 2), s(1, 2), s(0, 2), s(0, 1)).finished(); }
Mat3 strain_tensor(const Vec6& e) {
  Mat3 E;
  E << e[0], e[5] / 2, e[4] / 2, e[5] / 2, e[1], e[3] / 2, e[4] / 2, e[3] / 2, e[2];
  return E;
}

TEST(ElasticityMaterial, UniaxialStressAlongAndAcrossARotatedFibre) {
  const auto m = aniso();
  const Mat6 Cf = elasticity_matrix_fibre_frame(m);
  const double nu_sf = m.nu_along * m.E_across_kPa / m.E_along_kPa;
  std::mt19937 rng(7);
  std::normal_distribution<double> N;
  for (int trial = 0; trial < 5; ++trial) {
    const Vec3 f = Vec3(N(rng), N(rng), N(rng)).normalized();
    const Vec3 e = f.unitOrthogonal(), g = f.cross(e);
    const Mat6 S = elasticity_matrix_world(Cf, f).inverse();
    const Mat3 ea = strain_tensor(S * voigt_stress(f * f.transpose()));  // unit stress along f
    EXPECT_NEAR(f.dot(ea * f), 1 / m.E_along_kPa, 1e-13);
    EXPECT_NEAR(e.dot(ea * e), -m.nu_along / m.E_along_kPa, 1e-13);
    EXPECT_NEAR(g.dot(ea * g), -m.nu_along / m.E_along_kPa, 1e-13);
    const Mat3 ec = strain_tensor(S * voigt_stress(e * e.transpose()));  // across
    EXPECT_NEAR(e.dot(ec * e), 1 / m.E_across_kPa, 1e-13);
    EXPECT_NEAR(f.dot(ec * f), -nu_sf / m.E_across_kPa, 1e-13);
    EXPECT_NEAR(g.dot(ec * g), -m.nu_across / m.E_across_kPa, 1e-13);
    // Shear in a plane containing the fibre: gamma = tau / G_along.
    const Mat3 es = strain_tensor(S * voigt_stress(f * e.transpose() + e * f.transpose()));
    EXPECT_NEAR(2 * e.dot(es * f), 1 / m.G_along_kPa, 1e-12);
  }
}

TEST(Elasticity, PolarRotationMatchesTheSvd) {
  std::mt19937 rng(3);
  std::normal_distribution<double> N;
  for (int trial = 0; trial < 200; ++trial) {
    Mat3 F;
    if (trial < 100) {  // near rotations with strains up to 30%
      F = rotation(Vec3(N(rng), N(rng), N(rng)), 3 * N(rng)) * (Mat3::Identity() + 0.3 * Mat3::Random());
    } else {
      F = Mat3::Random();
    }
    bool inverted = false;
    const Mat3 R = polar_rotation(F, &inverted);
    EXPECT_EQ(inverted, F.determinant() <= 0);
    EXPECT_LT((R.transpose() * R - Mat3::Identity()).norm(), 1e-13);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-13);
    const Eigen::JacobiSVD<Mat3> svd(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Mat3 U = svd.matrixU();
    if ((U * svd.matrixV().transpose()).determinant() < 0) U.col(2) *= -1;
    EXPECT_LT((R - U * svd.matrixV().transpose()).norm(), 1e-12) << F;
    if (!inverted) {  // S = R^T F symmetric positive definite
      const Mat3 S = R.transpose() * F;
      EXPECT_LT((S - S.transpose()).norm(), 1e-12 * F.norm());
    }
  }
}

// ------------------------------------------------------------------------------ assembled K

TEST(Elasticity, PatchTestReproducesALinearFieldOnAnIrregularMesh) {
  const TetMesh mesh = jittered_box(Vec3i(4, 3, 5), Vec3(4, 3, 5), 0.25, 11);
  const P1Geometry geo = p1_geometry(mesh);
  ElasticityParams p;
  p.material = aniso();
  p.fibres = constant_fibres(mesh.tet_count(), Vec3(1, 2, -0.5));
  const SparseMatrix K = elastic_stiffness(mesh, geo, p);
  Mat3 A;
  A << 0.01, -0.02, 0.005, 0.03, -0.01, 0.02, -0.015, 0.007, 0.02;
  const Vec3 b(0.1, -0.2, 0.3);
  const Eigen::Index n = mesh.point_count();
  Eigen::VectorXd exact(3 * n);
  std::vector<char> fixed(static_cast<std::size_t>(3 * n), 0);
  int interior = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Vec3 x = mesh.points.row(i).transpose();
    exact.segment<3>(3 * i) = A * x + b;
    const bool bnd = (x.array().abs() < 1e-9).any() || std::abs(x.x() - 4) < 1e-9 ||
                     std::abs(x.y() - 3) < 1e-9 || std::abs(x.z() - 5) < 1e-9;
    for (int a = 0; a < 3; ++a) fixed[static_cast<std::size_t>(3 * i + a)] = bnd;
    interior += !bnd;
  }
  ASSERT_EQ(interior, 3 * 2 * 4);
  const Dirichlet bc(fixed);
  const Eigen::VectorXd u = bc.solve(K, Eigen::VectorXd::Zero(3 * n), exact);
  EXPECT_LT((u - exact).lpNorm<Eigen::Infinity>(), 1e-12);
}

TEST(Elasticity, StiffnessIsSymmetricPsdWithExactlySixRigidModes) {
  const TetMesh mesh = jittered_box(Vec3i(2, 2, 2), Vec3(2, 3, 2.5), 0.2, 5);
  const P1Geometry geo = p1_geometry(mesh);
  ElasticityParams p;
  p.material = aniso();
  p.fibres = random_fibres(mesh.tet_count(), 9);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> U(0.5, 2.0);
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) p.tet_scale.push_back(U(rng));
  const Eigen::MatrixXd K = Eigen::MatrixXd(elastic_stiffness(mesh, geo, p));
  ASSERT_EQ(K.rows(), 81);
  EXPECT_LT((K - K.transpose()).norm(), 1e-14 * K.norm());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(K);
  const Eigen::VectorXd ev = es.eigenvalues();
  const double top = ev.maxCoeff();
  int zero = 0;
  for (Eigen::Index i = 0; i < ev.size(); ++i) zero += std::abs(ev[i]) < 1e-12 * top;
  EXPECT_EQ(zero, 6);
  EXPECT_GT(ev.minCoeff(), -1e-12 * top);
  EXPECT_GT(ev[6], 1e-4 * top) << "smallest deformation mode";
  std::printf("[ elasticity ] 27-node mesh: |eig 0..5| <= %.2e, eig 6 = %.3e, max %.3e (kPa mm)\n",
              ev.head(6).cwiseAbs().maxCoeff(), ev[6], top);
  // Element matrices: same null space, and B^T C B vol equals the element's share of K.
  const Mat12 Ke = element_stiffness(geo.grad[0], geo.volume[0], Mat6::Identity());
  Eigen::Matrix<double, 12, 1> tr;
  for (int a = 0; a < 4; ++a) tr.segment<3>(3 * a) = Vec3(1, -2, 0.5);
  EXPECT_LT((Ke * tr).norm(), 1e-12 * Ke.norm());
}

TEST(Elasticity, RigidMotionsAndFiniteRotations) {
  const TetMesh mesh = jittered_box(Vec3i(3, 3, 4), Vec3(3, 3, 6), 0.25, 21, Vec3(-1, -2, 0.5));
  const P1Geometry geo = p1_geometry(mesh);
  ElasticityParams p;
  p.material = aniso();
  p.fibres = random_fibres(mesh.tet_count(), 4);
  const SparseMatrix K = elastic_stiffness(mesh, geo, p);
  const CorotationalElasticity corot(mesh, geo, p);
  EXPECT_LT((Eigen::MatrixXd(corot.rest_stiffness()) - Eigen::MatrixXd(K)).norm(), 1e-13 * K.norm());
  const Eigen::Index n = mesh.point_count();
  const double Kn = K.norm();
  Eigen::VectorXd t(3 * n), w(3 * n), rot(3 * n);
  const Vec3 omega(0.3, -0.1, 0.7), c(0.5, 0.2, -0.3);
  const Mat3 R = rotation(Vec3(1, 1, -2), 60 * kPi / 180);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Vec3 x = mesh.points.row(i).transpose();
    t.segment<3>(3 * i) = Vec3(0.4, -1.1, 2.0);
    w.segment<3>(3 * i) = omega.cross(x - c);
    rot.segment<3>(3 * i) = R * (x - c) + c - x + Vec3(0.4, -1.1, 2.0);
  }
  EXPECT_LT((K * t).norm(), 1e-13 * Kn * t.norm());
  EXPECT_LT((K * w).norm(), 1e-13 * Kn * w.norm());
  // A finite rotation is no rigid motion for the linear law: it sees the strain sym(R) - I
  // (its skew part is an infinitesimal rotation), a uniform contraction of 1 - cos 60 = 1/2
  // across the axis.
  Eigen::VectorXd strain(3 * n);
  const Mat3 Rs = 0.5 * (R + R.transpose()) - Mat3::Identity();
  for (Eigen::Index i = 0; i < n; ++i) strain.segment<3>(3 * i) = Rs * (mesh.points.row(i).transpose() - c);
  const Eigen::VectorXd Krot = K * rot, Ks = K * strain;
  EXPECT_LT((Krot - Ks).norm(), 1e-12 * Ks.norm());
  EXPECT_GT(rot.dot(Krot), 0.1 * strain.dot(Ks));
  const double linear = Krot.norm() / (Kn * rot.norm());
  // ... but is for the corotational one, which finds the rotation in every tet.
  Eigen::VectorXd f;
  std::vector<Mat3> Rt;
  long inverted = -1;
  corot.internal_forces(rot, f, Rt, &inverted);
  EXPECT_EQ(inverted, 0);
  const double corotational = f.norm() / (Kn * rot.norm());
  EXPECT_LT(f.norm(), 1e-12 * Krot.norm());
  double worst = 0;
  for (const auto& r : Rt) worst = std::max(worst, (r - R).norm());
  EXPECT_LT(worst, 1e-12);
  std::printf("[ elasticity ] 60 deg rotation: |K u|/(|K||u|) = %.3e linear, %.3e corotational\n", linear,
              corotational);
  // Small displacements: corotational = linear to second order in the displacement.
  std::mt19937 rng(8);
  std::normal_distribution<double> N;
  Eigen::VectorXd d(3 * n);
  for (Eigen::Index i = 0; i < 3 * n; ++i) d[i] = N(rng);
  double prev = 0;
  for (double eps : {1e-2, 1e-3}) {
    corot.internal_forces(eps * d, f, Rt);
    const double err = (f - K * (eps * d)).norm() / (K * (eps * d)).norm();
    if (prev > 0) {
      EXPECT_LT(err, 0.2 * prev);  // ~ eps: a factor 10 per decade
    }
    prev = err;
  }
  // A displacement field over rigid motion: forces equal K's on the deformation, rotated.
  Eigen::VectorXd big = rot, lin(3 * n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Vec3 x = mesh.points.row(i).transpose() - c;
    lin.segment<3>(3 * i) = 1e-2 * Vec3(x.y(), 0.5 * x.z(), -x.x());
    big.segment<3>(3 * i) += R * lin.segment<3>(3 * i);
  }
  corot.internal_forces(big, f, Rt);
  const Eigen::VectorXd Kl = K * lin;
  Eigen::VectorXd RKl(3 * n);
  for (Eigen::Index i = 0; i < n; ++i) RKl.segment<3>(3 * i) = R * Kl.segment<3>(3 * i);
  EXPECT_LT((f - RKl).norm(), 2e-2 * RKl.norm());  // equal to first order in the 1% strain
  // The rotated stiffness of a uniform rotation is Rb K Rb^T.
  std::vector<Mat3> Ru(static_cast<std::size_t>(mesh.tet_count()), R);
  Eigen::VectorXd out, v = d, Rv(3 * n);
  for (Eigen::Index i = 0; i < n; ++i) Rv.segment<3>(3 * i) = R.transpose() * v.segment<3>(3 * i);
  corot.apply_rotated_stiffness(Ru, v, out);
  const Eigen::VectorXd KRv = K * Rv;
  for (Eigen::Index i = 0; i < n; ++i) EXPECT_LT((out.segment<3>(3 * i) - R * KRv.segment<3>(3 * i)).norm(), 1e-12 * Kn * v.norm());
}

TEST(Elasticity, StiffnessScalesWithLengthAndRotatesWithTheFibres) {
  const TetMesh mesh = jittered_box(Vec3i(3, 2, 2), Vec3(3, 2, 2), 0.2, 13);
  ElasticityParams p;
  p.material = aniso();
  p.fibres = random_fibres(mesh.tet_count(), 17);
  const SparseMatrix K = elastic_stiffness(mesh, p1_geometry(mesh), p);
  for (double s : {1e3, 1e-3}) {
    TetMesh ms = mesh;
    ms.points *= s;
    const SparseMatrix Ks = elastic_stiffness(ms, p1_geometry(ms), p);
    EXPECT_LT((Ks - s * K).norm(), 1e-12 * s * K.norm()) << "scale " << s;
  }
  const Mat3 Q = rotation(Vec3(0.2, -1, 0.4), 1.1);
  TetMesh mr = mesh;
  mr.points = (mesh.points * Q.transpose()).eval();
  ElasticityParams pr = p;
  pr.fibres = (p.fibres * Q.transpose()).eval();
  const Eigen::MatrixXd Kr(elastic_stiffness(mr, p1_geometry(mr), pr));
  Eigen::MatrixXd Qb = Eigen::MatrixXd::Zero(K.rows(), K.cols());
  for (Eigen::Index i = 0; i < mesh.point_count(); ++i) Qb.block<3, 3>(3 * i, 3 * i) = Q;
  EXPECT_LT((Kr - Qb * Eigen::MatrixXd(K) * Qb.transpose()).norm(), 1e-12 * K.norm());
  // Rotating the mesh without the fibres changes K (the law is anisotropic).
  const Eigen::MatrixXd Kw(elastic_stiffness(mr, p1_geometry(mr), p));
  EXPECT_GT((Kw - Qb * Eigen::MatrixXd(K) * Qb.transpose()).norm(), 1e-3 * K.norm());
}

// Uniform stress sigma: consistent nodal loads of the traction sigma n on the boundary.
Eigen::VectorXd traction_loads(const TetMesh& mesh, const Mat3& sigma) {
  Eigen::VectorXd F = Eigen::VectorXd::Zero(3 * mesh.point_count());
  const Triangles B = boundary_faces(mesh);
  for (Eigen::Index k = 0; k < B.rows(); ++k) {
    const Vec3 a = mesh.points.row(B(k, 0)), b = mesh.points.row(B(k, 1)), c = mesh.points.row(B(k, 2));
    const Vec3 An = 0.5 * (b - a).cross(c - a);
    for (int i = 0; i < 3; ++i) F.segment<3>(3 * B(k, i)) += sigma * An / 3.0;
  }
  return F;
}

TEST(Elasticity, UniformStressAlongAndAcrossARotatedFibreOnAFreeBody) {
  const TetMesh mesh = jittered_box(Vec3i(3, 3, 3), Vec3(6, 5, 4), 0.2, 31);
  const P1Geometry geo = p1_geometry(mesh);
  const auto m = aniso();
  const double nu_sf = m.nu_along * m.E_across_kPa / m.E_along_kPa, s0 = 2.0;
  const Vec3 f = Vec3(0.6, -0.3, 0.74).normalized(), e = f.unitOrthogonal(), g = f.cross(e);
  ElasticityParams p;
  p.material = m;
  p.fibres = constant_fibres(mesh.tet_count(), f);
  const SparseMatrix K = elastic_stiffness(mesh, geo, p);
  struct Case {
    Vec3 d;
    double along_d, along_f, along_g;
  };
  for (const Case& c : {Case{f, s0 / m.E_along_kPa, s0 / m.E_along_kPa, -m.nu_along * s0 / m.E_along_kPa},
                        Case{e, s0 / m.E_across_kPa, -nu_sf * s0 / m.E_across_kPa, -m.nu_across * s0 / m.E_across_kPa}}) {
    double residual = 1;
    const Eigen::VectorXd u = solve_free_body(mesh, geo, K, traction_loads(mesh, s0 * c.d * c.d.transpose()), &residual);
    EXPECT_LT(residual, 1e-10);
    double worst = 0;
    for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) {
      const Mat3 eps = tet_strain(mesh, geo, u, t);
      worst = std::max({worst, std::abs(c.d.dot(eps * c.d) - c.along_d), std::abs(f.dot(eps * f) - c.along_f),
                        std::abs(g.dot(eps * g) - c.along_g)});
    }
    EXPECT_LT(worst, 1e-10 * s0 / m.E_across_kPa);
  }
}

TEST(Elasticity, ActiveStressShortensAFreeBarAlongItsFibre) {
  const double L = 30, W = 6, sigma = 5;
  const TetMesh mesh = jittered_box(Vec3i(10, 2, 2), Vec3(L, W, W), 0.2, 41);
  const P1Geometry geo = p1_geometry(mesh);
  TransverselyIsotropicMaterial m;
  m.E_along_kPa = 60;
  m.E_across_kPa = 30;
  m.nu_along = m.nu_across = 0.49;  // nearly incompressible
  ElasticityParams p;
  p.material = m;
  p.fibres = constant_fibres(mesh.tet_count(), Vec3::UnitX());
  const SparseMatrix K = elastic_stiffness(mesh, geo, p);
  const std::vector<double> s(static_cast<std::size_t>(mesh.tet_count()), sigma);
  Eigen::VectorXd F = Eigen::VectorXd::Zero(3 * mesh.point_count());
  add_active_stress_forces(mesh, geo, p.fibres, s, F);
  double residual = 1;
  const Eigen::VectorXd u = solve_free_body(mesh, geo, K, F, &residual);
  EXPECT_LT(residual, 1e-10);
  // A uniform strain (exact for P1): -sigma/E_along along, +nu_along sigma/E_along across.
  const double e_along = -sigma / m.E_along_kPa, e_across = m.nu_along * sigma / m.E_along_kPa;
  double worst = 0;
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) {
    const Mat3 eps = tet_strain(mesh, geo, u, t);
    Mat3 expected = Mat3::Zero();
    expected.diagonal() << e_along, e_across, e_across;
    worst = std::max(worst, (eps - expected).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-12);
  // End faces and side faces: mean positions (insensitive to the infinitesimal rotation that
  // solve_free_body's projection may leave in a uniform strain on an unsymmetric mesh).
  auto face_mean = [&](int axis, double value) {
    double s = 0;
    int k = 0;
    for (Eigen::Index i = 0; i < mesh.point_count(); ++i)
      if (std::abs(mesh.points(i, axis) - value) < 1e-9) s += mesh.points(i, axis) + u[3 * i + axis], ++k;
    return s / k;
  };
  const double dL = face_mean(0, L) - face_mean(0, 0) - L, dW = face_mean(1, W) - face_mean(1, 0) - W,
               dH = face_mean(2, W) - face_mean(2, 0) - W;
  EXPECT_NEAR(dL, e_along * L, 1e-10);
  EXPECT_NEAR(dW, e_across * W, 1e-10);
  EXPECT_NEAR(dH, e_across * W, 1e-10);
  EXPECT_GT(dW, 0);  // thickens across
  std::printf("[ elasticity ] active stress %.1f kPa on a %.0f mm bar: dL = %.4f mm (-sigma L/E_along = %.4f), "
              "dW = %+.5f mm\n", sigma, L, dL, -sigma / m.E_along_kPa * L, dW);
  // With rotations the forces turn with the tets.
  const Mat3 R = rotation(Vec3(1, 2, 3), 0.7);
  const std::vector<Mat3> Rt(static_cast<std::size_t>(mesh.tet_count()), R);
  Eigen::VectorXd Fr = Eigen::VectorXd::Zero(F.size());
  add_active_stress_forces(mesh, geo, p.fibres, s, Fr, &Rt);
  for (Eigen::Index i = 0; i < mesh.point_count(); ++i)
    EXPECT_LT((Fr.segment<3>(3 * i) - R * F.segment<3>(3 * i)).norm(), 1e-12 * F.norm());
}

TEST(Elasticity, PressureForcesAreTheVolumeGradient) {
  const TriMesh s = test::sphere(3, 7.0, Vec3(1, -2, 3));
  const double p = 1.3;
  Eigen::VectorXd F = Eigen::VectorXd::Zero(3 * s.V.rows());
  add_pressure_forces(s.V, s.F, p, F);
  Vec3 total = Vec3::Zero(), moment = Vec3::Zero();
  for (Eigen::Index i = 0; i < s.V.rows(); ++i) {
    total += F.segment<3>(3 * i);
    moment += Vec3(s.V.row(i)).cross(F.segment<3>(3 * i));
  }
  EXPECT_LT(total.norm(), 1e-12 * F.norm());
  EXPECT_LT(moment.norm(), 1e-11 * F.norm());
  // F . dx = p dV for a small random motion (central difference, exact to O(h^2)).
  std::mt19937 rng(1);
  std::normal_distribution<double> N;
  Points d(s.V.rows(), 3);
  for (Eigen::Index i = 0; i < d.rows(); ++i) d.row(i) << N(rng), N(rng), N(rng);
  const double h = 1e-5;
  const Points a = s.V + h * d, b = s.V - h * d;
  const double dV = (test::signed_volume(a, s.F) - test::signed_volume(b, s.F)) / (2 * h);
  double work = 0;
  for (Eigen::Index i = 0; i < d.rows(); ++i) work += F.segment<3>(3 * i).dot(d.row(i).transpose());
  EXPECT_NEAR(work, p * dV, 1e-6 * std::abs(p * dV));
}

TEST(Elasticity, InvertedTetsAreCounted) {
  const TetMesh mesh = jittered_box(Vec3i(2, 2, 2), Vec3(2, 2, 2), 0.0);
  const P1Geometry geo = p1_geometry(mesh);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(3 * mesh.point_count());
  double ratio = 0;
  EXPECT_EQ(count_inverted_tets(mesh, geo, u, &ratio), 0);
  EXPECT_NEAR(ratio, 1.0, 1e-12);
  // Push the centre node (1,1,1) past a corner: its tets fold.
  const Eigen::Index c = structured_index(Vec3i(2, 2, 2), 1, 1, 1);
  u.segment<3>(3 * c) = Vec3(1.6, 1.6, 1.6);
  const long bad = count_inverted_tets(mesh, geo, u, &ratio);
  EXPECT_GT(bad, 0);
  EXPECT_LT(ratio, 0);
  ElasticityParams p;
  p.material = isotropic_material(10, 0.3);
  const CorotationalElasticity corot(mesh, geo, p);
  Eigen::VectorXd f;
  std::vector<Mat3> R;
  long inverted = -1;
  corot.internal_forces(u, f, R, &inverted);
  EXPECT_EQ(inverted, bad);
  EXPECT_TRUE(f.allFinite());
  for (const auto& r : R) EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
}

TEST(Elasticity, BadParametersNameTheField) {
  const TetMesh mesh = jittered_box(Vec3i(1, 1, 2), Vec3(1, 1, 2), 0.0);
  const P1Geometry geo = p1_geometry(mesh);
  auto field_of = [&](const ElasticityParams& p) {
    try {
      elastic_stiffness(mesh, geo, p, "heart.h5");
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "heart.h5");
      return e.field();
    }
    return std::string("none");
  };
  ElasticityParams p;
  p.material = aniso();
  EXPECT_EQ(field_of(p), "fibres");  // anisotropic without fibres
  p.fibres = constant_fibres(mesh.tet_count() - 1, Vec3::UnitX());
  EXPECT_EQ(field_of(p), "fibres");
  p.fibres = constant_fibres(mesh.tet_count(), Vec3::UnitX());
  EXPECT_EQ(field_of(p), "none");
  p.fibres.row(3).setZero();
  EXPECT_EQ(field_of(p), "fibres[3]");
  p.fibres.row(3) << 1.01, 0, 0;
  EXPECT_EQ(field_of(p), "fibres[3]");
  p.fibres.row(3) << std::nan(""), 0, 0;
  EXPECT_EQ(field_of(p), "fibres[3]");
  p.fibres.row(3) << 0, 1, 0;
  p.tet_scale.assign(static_cast<std::size_t>(mesh.tet_count()), 1.0);
  p.tet_scale[5] = 0;
  EXPECT_EQ(field_of(p), "tet_scale[5]");
  p.tet_scale.pop_back();
  EXPECT_EQ(field_of(p), "tet_scale");
  p.tet_scale.clear();
  p.material.E_along_kPa = -1;
  EXPECT_EQ(field_of(p), "E_along_kPa");
  ElasticityParams iso;
  iso.material = isotropic_material(10, 0.3);
  EXPECT_EQ(field_of(iso), "none");  // isotropic needs no fibres
  EXPECT_THROW(CorotationalElasticity(mesh, geo, p, "heart.h5"), InputError);
}

// ------------------------------------------------------------------------- Lamé's sphere

struct LameCase {
  double a = 10, b = 16, E = 30, p = 1;  // mm, mm, kPa, kPa
  double ur(double r, double nu) const {
    return p * a * a * a / (E * (b * b * b - a * a * a)) * ((1 - 2 * nu) * r + (1 + nu) * b * b * b / (2 * r * r));
  }
};

TetMesh hollow_sphere(const LameCase& L, double h) {
  TetCriteria c;
  c.facet_size_mm = h;
  c.cell_size_mm = h;
  c.facet_distance_mm = 0.05 * h;
  return tetrahedralize_surface(test::join(test::sphere(4, L.b), test::sphere(4, L.a)), c);
}

struct LameError {
  double radial = 0, vector = 0;  // relative lumped-mass L2 errors
};

LameError lame_error(const TetMesh& mesh, const P1Geometry& geo, const LameCase& L, double nu,
                     const Eigen::VectorXd& u) {
  const Eigen::VectorXd m = lumped_mass(mesh, geo);
  Eigen::VectorXd diff(u.size());
  double er = 0, nr = 0;
  for (Eigen::Index i = 0; i < mesh.point_count(); ++i) {
    const Vec3 x = mesh.points.row(i).transpose();
    const double r = x.norm(), ue = L.ur(r, nu);
    er += m[i] * std::pow(u.segment<3>(3 * i).dot(x / r) - ue, 2);
    nr += m[i] * ue * ue;
    diff.segment<3>(3 * i) = u.segment<3>(3 * i) - ue * x / r;
  }
  remove_rigid_motion(mesh, geo, diff);  // the error modulo rigid motions (none in u_exact)
  double ev = 0;
  for (Eigen::Index i = 0; i < mesh.point_count(); ++i) ev += m[i] * diff.segment<3>(3 * i).squaredNorm();
  return {std::sqrt(er / nr), std::sqrt(ev / nr)};
}

// Inner boundary triangles oriented out of the cavity (toward the centre's outside = +r).
Triangles cavity_surface(const TetMesh& mesh, double r_split) {
  const Triangles B = boundary_faces(mesh);
  std::vector<Eigen::Index> keep;
  for (Eigen::Index k = 0; k < B.rows(); ++k) {
    const Vec3 c = (mesh.points.row(B(k, 0)) + mesh.points.row(B(k, 1)) + mesh.points.row(B(k, 2))) / 3.0;
    if (c.norm() < r_split) keep.push_back(k);
  }
  Triangles T(static_cast<Eigen::Index>(keep.size()), 3);
  for (std::size_t k = 0; k < keep.size(); ++k) T.row(static_cast<Eigen::Index>(k)) << B(keep[k], 0), B(keep[k], 2), B(keep[k], 1);
  return T;
}

// P1 converges in L2 like h^2 for nu = 0.3; at nu = 0.49 linear tets lock (the discrete
// displacement is far too small on these meshes) and converge slower. Rigid modes: the
// six-constraint solve of solve_free_body (3-2-1 supports, then the lumped-mass projection).
TEST(ElasticityLame, HollowSphereUnderPressureConvergesWithH) {
  const LameCase L;
  const double hs[3] = {2.4, 1.7, 1.2};  // CGAL cell and facet sizes (mm)
  std::vector<TetMesh> meshes;
  for (double h : hs) meshes.push_back(hollow_sphere(L, h));
  std::vector<double> err[2];
  for (int c = 0; c < 2; ++c) {
    const double nu = c == 0 ? 0.3 : 0.49;
    double prev_h = 0;
    for (std::size_t k = 0; k < meshes.size(); ++k) {
      const TetMesh& mesh = meshes[k];
      const P1Geometry geo = p1_geometry(mesh);
      ElasticityParams p;
      p.material = isotropic_material(L.E, nu);
      const SparseMatrix K = elastic_stiffness(mesh, geo, p);
      const Triangles cavity = cavity_surface(mesh, 0.5 * (L.a + L.b));
      // Outward-from-the-cavity orientation: the signed volume of the cavity is positive.
      ASSERT_GT(test::signed_volume(mesh.points, cavity), 0);
      Eigen::VectorXd F = Eigen::VectorXd::Zero(3 * mesh.point_count());
      add_pressure_forces(mesh.points, cavity, L.p, F);
      double residual = 1;
      const Eigen::VectorXd u = solve_free_body(mesh, geo, K, F, &residual);
      EXPECT_LT(residual, 1e-9);
      const LameError e = lame_error(mesh, geo, L, nu, u);
      const double h = tet_quality(mesh).mean_edge_mm;
      const double rate = k > 0 ? std::log(err[c].back() / e.radial) / std::log(prev_h / h) : 0;
      std::printf("[ lame ] nu %.2f: %6ld nodes %7ld tets, mean edge %.2f mm: radial L2 error %.3f%%, "
                  "vector %.3f%%, rate %.2f\n",
                  nu, static_cast<long>(mesh.point_count()), static_cast<long>(mesh.tet_count()), h,
                  100 * e.radial, 100 * e.vector, rate);
      if (k > 0) {
        EXPECT_LT(e.radial, err[c].back());
      }
      err[c].push_back(e.radial);
      prev_h = h;
    }
  }
  EXPECT_LT(err[0].back(), 0.03);  // measured 2.6% (32,022 tets)
  EXPECT_LT(err[1].back(), 0.25);  // measured 18%
  for (std::size_t k = 0; k < meshes.size(); ++k) EXPECT_GT(err[1][k], 4 * err[0][k]);  // locking: 5.7-7x
}

// ------------------------------------------------------------------------- twisted beam

// Preconditioned conjugate gradients on the free dofs: A x = b, M^-1 = the factored K0.
template <class Apply>
int pcg(Apply&& A, const SparseSpdSolver& M, const Eigen::VectorXd& b, Eigen::VectorXd& x, double rtol) {
  Eigen::VectorXd r = b, z, p, q;
  A(x, q);
  r -= q;
  M.solve(r, z);
  p = z;
  double rz = r.dot(z);
  const double stop = rtol * b.norm();
  for (int it = 1; it <= 500; ++it) {
    A(p, q);
    const double alpha = rz / p.dot(q);
    x += alpha * p;
    r -= alpha * q;
    if (r.norm() <= stop) return it;
    M.solve(r, z);
    const double rz_new = r.dot(z);
    p = z + (rz_new / rz) * p;
    rz = rz_new;
  }
  return 500;
}

struct BeamShape {
  double volume_ratio = 0;  // deformed / rest volume
  double mid_radius = 0;    // mean distance of the mid-length surface nodes from the axis / rest
  double mid_angle_deg = 0; // mean rotation of the mid-length section about the axis
  double max_radius = 0;    // largest distance of any node from the axis / rest
};

BeamShape beam_shape(const TetMesh& mesh, const Eigen::VectorXd& u, double half, double L) {
  BeamShape b;
  double v0 = 0, v = 0;
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) {
    Vec3 X[4], x[4];
    for (int i = 0; i < 4; ++i) {
      X[i] = mesh.points.row(mesh.tets(t, i)).transpose();
      x[i] = X[i] + u.segment<3>(3 * mesh.tets(t, i));
    }
    v0 += (X[1] - X[0]).cross(X[2] - X[0]).dot(X[3] - X[0]) / 6;
    v += (x[1] - x[0]).cross(x[2] - x[0]).dot(x[3] - x[0]) / 6;
  }
  b.volume_ratio = v / v0;
  double r0 = 0, r = 0, ang = 0, rmax = 0, rmax0 = 0;
  int k = 0;
  for (Eigen::Index i = 0; i < mesh.point_count(); ++i) {
    const Vec3 X = mesh.points.row(i).transpose(), x = X + u.segment<3>(3 * i);
    rmax = std::max(rmax, x.head<2>().norm());
    rmax0 = std::max(rmax0, X.head<2>().norm());
    if (std::abs(X.z() - 0.5 * L) > 1e-9 || X.head<2>().cwiseAbs().maxCoeff() < half - 1e-9) continue;
    r0 += X.head<2>().norm();
    r += x.head<2>().norm();
    ang += std::atan2(X.x() * x.y() - X.y() * x.x(), X.head<2>().dot(x.head<2>()));
    ++k;
  }
  b.mid_radius = r / r0;
  b.mid_angle_deg = ang / k * 180 / kPi;
  b.max_radius = rmax / rmax0;
  return b;
}

TEST(ElasticityBeam, TwistedByNinetyDegreesLinearAgainstCorotational) {
  const double half = 5, L = 40, theta = kPi / 2;
  StructuredBoxParams bp;
  bp.origin = Vec3(-half, -half, 0);
  bp.cells = Vec3i(6, 6, 24);
  bp.spacing = Vec3(2 * half / 6, 2 * half / 6, L / 24);
  const TetMesh mesh = structured_box(bp);
  const P1Geometry geo = p1_geometry(mesh);
  ElasticityParams p;
  p.material = isotropic_material(30, 0.3);
  const CorotationalElasticity corot(mesh, geo, p);
  const SparseMatrix& K0 = corot.rest_stiffness();
  const Eigen::Index n = mesh.point_count();
  // Clamped at z = 0, the end z = L turned rigidly by theta about the axis.
  std::vector<char> fixed(static_cast<std::size_t>(3 * n), 0);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(3 * n);
  const Mat3 Rend = rotation(Vec3::UnitZ(), theta);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Vec3 X = mesh.points.row(i).transpose();
    const bool clamp = X.z() < 1e-9, end = X.z() > L - 1e-9;
    if (!clamp && !end) continue;
    for (int a = 0; a < 3; ++a) fixed[static_cast<std::size_t>(3 * i + a)] = 1;
    if (end) u.segment<3>(3 * i) = Rend * X - X;
  }
  const Dirichlet bc(fixed);
  const SparseSpdSolver K0f(bc.reduce(K0));
  // Linear: one solve.
  Eigen::VectorXd ulin = u;
  {
    Eigen::VectorXd uf = u;
    bc.scatter(Eigen::VectorXd::Zero(bc.nf), uf);
    bc.scatter(K0f.solve(bc.gather(-(K0 * uf))), ulin);
  }
  // Corotational: start from the rigid twist R(theta z / L) and iterate
  // u <- u - K_R^-1 r(u) on the free dofs, K_R the rotated stiffness solved by CG with the
  // factored rest stiffness K0 as the preconditioner.
  Eigen::VectorXd uc = u;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Vec3 X = mesh.points.row(i).transpose();
    if (!fixed[static_cast<std::size_t>(3 * i)]) uc.segment<3>(3 * i) = rotation(Vec3::UnitZ(), theta * X.z() / L) * X - X;
  }
  Eigen::VectorXd f, full, out;
  std::vector<Mat3> R;
  long inverted = 0;
  double rel = 1;
  int outer = 0, inner = 0;
  for (; outer < 50; ++outer) {
    corot.internal_forces(uc, f, R, &inverted);
    const Eigen::VectorXd rf = bc.gather(f);
    rel = rf.norm() / f.norm();
    if (rel < 1e-10) break;
    auto apply = [&](const Eigen::VectorXd& vf, Eigen::VectorXd& q) {
      full = Eigen::VectorXd::Zero(3 * n);
      bc.scatter(vf, full);
      corot.apply_rotated_stiffness(R, full, out);
      q = bc.gather(out);
    };
    Eigen::VectorXd d = Eigen::VectorXd::Zero(bc.nf);
    inner += pcg(apply, K0f, -rf, d, 1e-3);
    Eigen::VectorXd step = Eigen::VectorXd::Zero(3 * n);
    bc.scatter(d, step);
    uc += step;
  }
  EXPECT_LT(rel, 1e-10) << "corotational iterations did not converge";
  EXPECT_EQ(inverted, 0);
  double min_ratio = 0;
  const long inverted_linear = count_inverted_tets(mesh, geo, ulin, &min_ratio);
  const BeamShape sl = beam_shape(mesh, ulin, half, L), sc = beam_shape(mesh, uc, half, L);
  std::printf("[ beam ] 10x10x40 mm, %ld tets, twisted 90 deg: corotational converged in %d iterations "
              "(%d CG steps preconditioned by K0), |r|/|f| = %.1e\n",
              static_cast<long>(mesh.tet_count()), outer, inner, rel);
  std::printf("[ beam ]   linear:       volume x%.4f, mid-length radius x%.4f, mid section turned %.1f deg, "
              "max radius x%.3f, %ld inverted tets (min volume ratio %.3f)\n",
              sl.volume_ratio, sl.mid_radius, sl.mid_angle_deg, sl.max_radius, inverted_linear, min_ratio);
  std::printf("[ beam ]   corotational: volume x%.4f, mid-length radius x%.4f, mid section turned %.1f deg, "
              "max radius x%.3f\n",
              sc.volume_ratio, sc.mid_radius, sc.mid_angle_deg, sc.max_radius);
  // Truths: the twist is uniform along a prismatic bar (St Venant), so the mid section turns by
  // theta / 2, and torsion is isochoric to first order in the strain (here r theta / L <= 0.28).
  EXPECT_NEAR(sc.mid_angle_deg, 45.0, 1.0);
  EXPECT_NEAR(sc.volume_ratio, 1.0, 0.03);
  EXPECT_NEAR(sc.mid_radius, 1.0, 0.03);
  // The linear solution (its strain is sym(grad u), blind to finite rotations) grows the beam:
  // measured x1.31 in volume, x1.13 in mid-length radius, the section turned 26 deg only, and
  // a tet inverted.
  EXPECT_GT(sl.volume_ratio, 1.2);
  EXPECT_GT(sl.mid_radius, 1.08);
  EXPECT_GT(sl.max_radius, 1.2);
  EXPECT_LT(sl.mid_angle_deg, 35.0);
  EXPECT_LT(sc.max_radius, 1.02);
}

}  // namespace
}  // namespace proheart
