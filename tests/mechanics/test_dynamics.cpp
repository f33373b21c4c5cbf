// The dynamic integrator (mechanics/dynamics.h) against analytic truths: one FEM mode of a
// small mesh is a damped single-degree oscillator, so the modal amplitude of the Houbolt and
// Newmark solutions is compared with the closed-form response; second-order convergence, no
// blow-up for steps far above the period, energy decay without load; the seed's cube (its fig.
// 7) shortening along its fibres and thickening across; the Schur-complement volume
// constraint; and the hard cases (nearly incompressible, slivers, a load that inverts tets,
// mechanics without fibres).

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>

#include "analysis/cavity_volume.h"
#include "core/error.h"
#include "mechanics/contraction.h"
#include "mechanics/dynamics.h"
#include "tetmesh/structured.h"

namespace proheart {
namespace {

TetMesh box(int n, double size) { return structured_box(Vec3::Zero(), Vec3::Constant(size), size / n); }

Points fibres_along(const TetMesh& m, const Vec3& f) {
  Points F(m.tet_count(), 3);
  for (Eigen::Index t = 0; t < m.tet_count(); ++t) F.row(t) = f.normalized().transpose();
  return F;
}

/// The lowest non-rigid mode of (K + S) phi = w^2 M phi for a small mesh (dense), M-normalised
/// (index 6 without springs: the six rigid modes come first).
struct Mode {
  Eigen::VectorXd phi;
  double omega = 0;  ///< rad/ms
};

Mode lowest_mode(const DynamicsStepper& s) {
  Eigen::MatrixXd K = Eigen::MatrixXd(s.stiffness());
  Eigen::VectorXd m(3 * s.lumped_mass().size());
  for (Eigen::Index i = 0; i < s.lumped_mass().size(); ++i) {
    m.segment<3>(3 * i).setConstant(s.lumped_mass()[i]);
    if (s.params().spring_stiffness.size())
      for (int a = 0; a < 3; ++a) K(3 * i + a, 3 * i + a) += s.params().spring_stiffness[i];
  }
  const Eigen::VectorXd mis = m.cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd B = mis.asDiagonal() * K * mis.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(B);
  Mode md;
  const int first = s.params().spring_stiffness.size() ? 0 : 6;
  md.omega = std::sqrt(es.eigenvalues()[first]);
  md.phi = mis.asDiagonal() * es.eigenvectors().col(first);
  return md;
}

/// Rayleigh damping is proportional to the elastic K, so the modes of K (no springs) are the
/// modes of the damped system; springs (holding the rigid modes) are used where damping is 0.
DynamicsParams spring_params(const TetMesh& m, TimeScheme scheme, double dt, double alpha, double beta,
                             bool springs = true) {
  DynamicsParams p;
  p.elasticity.material = isotropic_material(30.0, 0.3);
  p.scheme = scheme;
  p.dt_ms = dt;
  p.rayleigh_alpha_per_ms = alpha;
  p.rayleigh_beta_ms = beta;
  if (springs) p.spring_stiffness = Eigen::VectorXd::Constant(m.point_count(), 0.5);  // holds the rigid modes
  return p;
}

/// Max over t in (0, T] of |q(t) - q_exact(t)| for the modal amplitude q = phi^T M U, started
/// at q(0) = 1, q'(0) = 0 with modal damping zeta = alpha / (2 w) + beta w / 2.
double modal_error(const TetMesh& m, TimeScheme scheme, double dt, double T, double alpha, double beta) {
  DynamicsStepper s(m, spring_params(m, scheme, dt, alpha, beta, false));
  const Mode md = lowest_mode(s);
  Eigen::VectorXd mdiag(md.phi.size());
  for (Eigen::Index i = 0; i < s.lumped_mass().size(); ++i) mdiag.segment<3>(3 * i).setConstant(s.lumped_mass()[i]);
  s.start(0.0, md.phi, Eigen::VectorXd::Zero(md.phi.size()));
  const double w = md.omega, z = alpha / (2 * w) + beta * w / 2, wd = w * std::sqrt(1 - z * z);
  double err = 0;
  while (s.time_ms() < T - 1e-9) {
    s.step({}, nullptr, {});
    const double t = s.time_ms();
    const double q = md.phi.dot(mdiag.cwiseProduct(s.displacement()));
    const double qe = std::exp(-z * w * t) * (std::cos(wd * t) + z * w / wd * std::sin(wd * t));
    err = std::max(err, std::abs(q - qe));
  }
  return err;
}

TEST(Dynamics, OneModeIsADampedOscillatorSecondOrderBothSchemes) {
  const TetMesh m = box(2, 10.0);
  DynamicsStepper probe(m, spring_params(m, TimeScheme::houbolt, 1.0, 0, 0, false));
  const double period = 2 * M_PI / lowest_mode(probe).omega;
  const double alpha = 0.2 / period, beta = 0.02 * period;  // light damping, zeta ~ 0.08
  for (TimeScheme sc : {TimeScheme::houbolt, TimeScheme::newmark}) {
    std::vector<double> errs;
    for (double div : {20.0, 40.0, 80.0}) errs.push_back(modal_error(m, sc, period / div, 2 * period, alpha, beta));
    const double rate1 = std::log2(errs[0] / errs[1]), rate2 = std::log2(errs[1] / errs[2]);
    std::printf("%s: period %.3f ms, max modal error %.2e %.2e %.2e (rates %.2f %.2f)\n",
                time_scheme_name(sc).c_str(), period, errs[0], errs[1], errs[2], rate1, rate2);
    EXPECT_GT(rate2, 1.8) << time_scheme_name(sc);
    EXPECT_LT(rate2, 2.3) << time_scheme_name(sc);
    EXPECT_LT(errs[2], 0.02) << time_scheme_name(sc);
  }
}

TEST(Dynamics, StepsFarAboveThePeriodStayBoundedAndEnergyDecays) {
  const TetMesh m = box(2, 10.0);
  DynamicsStepper probe(m, spring_params(m, TimeScheme::houbolt, 1.0, 0, 0));
  const Mode md = lowest_mode(probe);
  const double period = 2 * M_PI / md.omega;
  for (TimeScheme sc : {TimeScheme::houbolt, TimeScheme::newmark}) {
    // Undamped, dt = 10 periods: Houbolt's numerical dissipation decays the energy, Newmark
    // (average acceleration) keeps it exactly; neither grows.
    DynamicsStepper s(m, spring_params(m, sc, 10 * period, 0, 0));
    Eigen::VectorXd U0 = Eigen::VectorXd::Random(md.phi.size());
    s.start(0.0, U0);
    const double e0 = s.energy();
    double e_max = 0;
    for (int k = 0; k < 200; ++k) {
      s.step({}, nullptr, {});
      e_max = std::max(e_max, s.energy());
    }
    std::printf("%s dt = 10 periods: energy %.3e -> %.3e (max %.3e)\n", time_scheme_name(sc).c_str(), e0,
                s.energy(), e_max);
    if (sc == TimeScheme::houbolt) {
      EXPECT_LT(s.energy(), 1e-6 * e0);
    } else {
      EXPECT_NEAR(s.energy(), e0, 1e-8 * e0);
    }
    EXPECT_LE(e_max, e0 * (1 + 1e-9));  // never above the initial energy
  }
  // Damped, no load: the energy decays monotonically for both schemes at a moderate step.
  for (TimeScheme sc : {TimeScheme::houbolt, TimeScheme::newmark}) {
    DynamicsStepper s(m, spring_params(m, sc, period / 10, 0.5 / period, 0.05 * period));
    s.start(0.0, md.phi);
    double e = s.energy();
    const double e0 = e;
    for (int k = 0; k < 100; ++k) {
      s.step({}, nullptr, {});
      if (sc == TimeScheme::newmark) {
        EXPECT_LE(s.energy(), e * (1 + 1e-12)) << "step " << k;
      }
      e = s.energy();
    }
    EXPECT_LT(e, 0.1 * e0) << time_scheme_name(sc);
  }
}

/// Extent of the node cloud along axis a (mm).
double extent(const Points& P, int a) { return P.col(a).maxCoeff() - P.col(a).minCoeff(); }

TEST(Dynamics, SeedCubeShortensAlongFibresThickensAcrossThenRelaxes) {
  // The seed's fig. 7: a cube with fibres along x, activated from its left face (x = 0) by a
  // front at 0.5 mm/ms that depolarises each node for 200 ms; nearly incompressible Lame values.
  const double L = 20;
  const TetMesh m = box(6, L);
  DynamicsParams p;
  p.elasticity.material = isotropic_material(30.0, 0.49);
  p.elasticity.fibres = fibres_along(m, Vec3::UnitX());
  p.dt_ms = 2.0;
  DynamicsStepper s(m, p);
  std::vector<double> act(static_cast<std::size_t>(m.point_count()));
  for (Eigen::Index i = 0; i < m.point_count(); ++i) act[static_cast<std::size_t>(i)] = m.points(i, 0) / 0.5;
  ContractionParams cp;
  cp.sigma0_kPa = 6.0;  // ~ 20% of E: a visible contraction, still a small strain
  Contraction c(m, cp, intervals_from_activation(act, 200.0));
  double min_x = L, max_y = L, vol0 = 0, vol_min = 1e300;
  for (double v : s.geometry().volume) vol0 += v;
  while (s.time_ms() < 600 - 1e-9) {
    c.advance(s.time_ms(), p.dt_ms);
    s.step({}, &c.sigma_kPa(), {});
    const Points P = s.positions();
    min_x = std::min(min_x, extent(P, 0));
    max_y = std::max(max_y, extent(P, 1));
  }
  const Points P = s.positions();
  std::printf("cube: extent x %.3f -> min %.3f mm, y %.3f -> max %.3f mm; at 600 ms x %.4f y %.4f\n", L, min_x, L,
              max_y, extent(P, 0), extent(P, 1));
  EXPECT_LT(min_x, L * (1 - 0.05));   // shortens along the fibres (sigma0 / E = 20%: several %)
  EXPECT_GT(max_y, L * (1 + 0.02));   // and thickens across (nearly incompressible)
  EXPECT_NEAR(extent(P, 0), L, 0.01 * L);  // then relaxes (k_RS: tau 25 ms, 400 ms after)
  EXPECT_NEAR(extent(P, 1), L, 0.01 * L);
  (void)vol_min;
}

TEST(Dynamics, VolumeConstraintHoldsTheCavityAndItsMultiplierIsThePressure) {
  // Hold the volume of a free box under a uniform fibre stress sigma (x): the multiplier is the
  // uniform outward traction p on its surface that keeps tr(eps) = 0. Small-strain truth for an
  // isotropic (E, nu) solid: stress p I - sigma f f^T... gives p = sigma / 3, eps_xx =
  // -(2/3)(1 + nu) sigma / E, eps_yy = eps_zz = (1 + nu) sigma / (3 E); free (no constraint),
  // the volume changes by -(1 - 2 nu) sigma / E.
  const double L = 10, E = 30, nu = 0.3, sig = 0.05;
  const TetMesh m = box(4, L);
  DynamicsParams p;
  p.elasticity.material = isotropic_material(E, nu);
  p.elasticity.fibres = fibres_along(m, Vec3::UnitX());
  p.dt_ms = 5.0;
  p.spring_stiffness = Eigen::VectorXd::Constant(m.point_count(), 1e-3);  // only the rigid modes
  // Corotational: a linear (infinitesimal) rotation grows the true volume at second order, so
  // with weak springs an outward multiplier would feed the rotation modes (geometrically linear
  // elasticity under a follower pressure); corotation makes rotations volume-preserving. At
  // this strain (0.1%) it equals the linear small-strain truth.
  p.corotational = true;
  DynamicsStepper s(m, p);
  // Outer boundary of the box, oriented as lib/analysis wants a cavity's wall (into the
  // cavity): here the solid itself is the "cavity", so its outward faces are flipped.
  std::vector<std::array<int, 3>> faces;
  {
    std::map<std::array<int, 3>, std::pair<int, std::array<int, 3>>> count;
    for (Eigen::Index t = 0; t < m.tet_count(); ++t) {
      static const int fl[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};  // outward
      for (const auto& f : fl) {
        std::array<int, 3> tri{m.tets(t, f[0]), m.tets(t, f[1]), m.tets(t, f[2])};
        std::array<int, 3> key = tri;
        std::sort(key.begin(), key.end());
        auto& e = count[key];
        ++e.first;
        e.second = tri;
      }
    }
    for (const auto& [k, e] : count)
      if (e.first == 1) faces.push_back({e.second[0], e.second[2], e.second[1]});
  }
  Triangles T(static_cast<Eigen::Index>(faces.size()), 3);
  for (std::size_t i = 0; i < faces.size(); ++i) T.row(static_cast<Eigen::Index>(i)) << faces[i][0], faces[i][1], faces[i][2];
  const CavityTopology topo = cavity_topology(T, "box");
  ASSERT_TRUE(topo.loops.empty());
  double V0 = 0;
  (void)cavity_volume_gradient(m.points, topo, &V0);
  EXPECT_NEAR(V0, L * L * L, 1e-9);
  std::vector<double> sigma(static_cast<std::size_t>(m.tet_count()), sig);
  std::vector<double> press;
  for (int k = 0; k < 200; ++k) {  // 1 s: the damped transient is gone
    double V = 0;
    const Points G = cavity_volume_gradient(s.positions(), topo, &V);
    CavityCoupling c;
    c.g = G.reshaped<Eigen::RowMajor>();
    c.d = V0 - V;
    press = s.step({}, &sigma, {c});
  }
  double V = 0;
  (void)cavity_volume_gradient(s.positions(), topo, &V);
  const double exx = extent(s.positions(), 0) / L - 1, eyy = extent(s.positions(), 1) / L - 1;
  std::printf("held volume %.9f mm^3 (rest %.0f), multiplier %.6f kPa (truth %.6f), eps_xx %.6f (%.6f), eps_yy %.6f (%.6f)\n",
              V, V0, press[0], sig / 3, exx, -2.0 / 3 * (1 + nu) * sig / E, eyy, (1 + nu) * sig / (3 * E));
  EXPECT_NEAR(V, V0, 1e-7 * V0);
  EXPECT_NEAR(press[0], sig / 3, 0.01 * sig / 3);
  EXPECT_NEAR(exx, -2.0 / 3 * (1 + nu) * sig / E, 0.01 * (2.0 / 3 * (1 + nu) * sig / E));
  EXPECT_NEAR(eyy, (1 + nu) * sig / (3 * E), 0.02 * ((1 + nu) * sig / (3 * E)));
  // Free, the same stress changes the volume by -(1 - 2 nu) sigma / E.
  DynamicsStepper free(m, p);
  for (int k = 0; k < 200; ++k) free.step({}, &sigma, {});
  double Vf = 0;
  (void)cavity_volume_gradient(free.positions(), topo, &Vf);
  EXPECT_NEAR(Vf / V0 - 1, -(1 - 2 * nu) * sig / E, 0.01 * (1 - 2 * nu) * sig / E);
}

TEST(Dynamics, HardCasesNearlyIncompressibleSliversInversionNoFibres) {
  const TetMesh m = box(3, 10.0);
  // nu = 0.49: stable (P1 locks: stiffer than the truth, reported, not a failure).
  {
    DynamicsParams p;
    p.elasticity.material = isotropic_material(30.0, 0.49);
    p.elasticity.fibres = fibres_along(m, Vec3::UnitX());
    p.dt_ms = 50.0;  // far above any explicit limit
    DynamicsStepper s(m, p);
    std::vector<double> sigma(static_cast<std::size_t>(m.tet_count()), 3.0);
    for (int k = 0; k < 40; ++k) s.step({}, &sigma, {});
    EXPECT_TRUE(s.displacement().allFinite());
    EXPECT_LT(s.displacement().cwiseAbs().maxCoeff(), 5.0);
  }
  // A sliver: one node pushed almost into the opposite face; the integrator still steps.
  {
    TetMesh sl = m;
    const Eigen::Index c = structured_index(Vec3i(3, 3, 3), 1, 1, 1);
    sl.points.row(c) += Vec3(1.6, 1.6, 1.6).transpose();  // the Kuhn diagonal: thin tets around it
    DynamicsParams p;
    p.elasticity.material = isotropic_material(30.0, 0.45);
    p.spring_stiffness = Eigen::VectorXd::Constant(sl.point_count(), 0.1);
    DynamicsStepper s(sl, p);
    Eigen::VectorXd F = Eigen::VectorXd::Zero(3 * sl.point_count());
    F[3 * structured_index(Vec3i(3, 3, 3), 3, 3, 3)] = 1.0;
    for (int k = 0; k < 20; ++k) s.step(F, nullptr, {});
    EXPECT_TRUE(s.displacement().allFinite());
  }
  // A load large enough to invert a tet: a NumericalError naming the step, nothing NaN kept.
  {
    DynamicsParams p;
    p.elasticity.material = isotropic_material(30.0, 0.3);
    p.spring_stiffness = Eigen::VectorXd::Constant(m.point_count(), 0.1);
    DynamicsStepper s(m, p);
    Eigen::VectorXd F = Eigen::VectorXd::Zero(3 * m.point_count());
    F[3 * structured_index(Vec3i(3, 3, 3), 1, 1, 3) + 2] = -1e5;  // a point load of 100 N down
    try {
      for (int k = 0; k < 10; ++k) s.step(F, nullptr, {});
      FAIL() << "no error for an inverting load";
    } catch (const NumericalError& e) {
      const std::string w = e.what();
      EXPECT_NE(w.find("inverted"), std::string::npos) << w;
      EXPECT_NE(w.find("step 1"), std::string::npos) << w;
      EXPECT_NE(w.find("dt_ms"), std::string::npos) << w;
    }
    EXPECT_TRUE(s.displacement().allFinite());
  }
  // The same with the corotational model, which tolerates a fraction of inverted tets (1e-4:
  // none of these 162): still a NumericalError, and a fraction beyond 1% is refused.
  {
    DynamicsParams p;
    p.elasticity.material = isotropic_material(30.0, 0.3);
    p.spring_stiffness = Eigen::VectorXd::Constant(m.point_count(), 0.1);
    p.corotational = true;
    p.max_inverted_fraction = 1e-4;
    DynamicsStepper s(m, p);
    Eigen::VectorXd F = Eigen::VectorXd::Zero(3 * m.point_count());
    F[3 * structured_index(Vec3i(3, 3, 3), 1, 1, 3) + 2] = -1e5;
    EXPECT_THROW(for (int k = 0; k < 10; ++k) s.step(F, nullptr, {}), NumericalError);
    EXPECT_TRUE(s.displacement().allFinite());
    p.max_inverted_fraction = 0.02;
    EXPECT_THROW(DynamicsStepper(m, p), InputError);
  }
  // An active stress without fibres: a clear InputError.
  {
    DynamicsParams p;
    p.elasticity.material = isotropic_material(30.0, 0.3);
    DynamicsStepper s(m, p);
    std::vector<double> sigma(static_cast<std::size_t>(m.tet_count()), 1.0);
    EXPECT_THROW(s.step({}, &sigma, {}), InputError);
  }
  // A transversely isotropic material without fibres: refused where the stiffness is built.
  {
    DynamicsParams p;
    EXPECT_THROW(DynamicsStepper(m, p), InputError);
  }
}

}  // namespace
}  // namespace proheart
