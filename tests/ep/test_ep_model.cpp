// The seed's Aliev-Panfilov model against truths: its 0D APD (independent SciPy integration),
// the bistable front speed on a slab as h and dt shrink, the across/along velocity ratio,
// refractoriness, stability bounds and blow-up detection, bad fibres and sliver tets.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "ep/aliev_panfilov.h"
#include "ep/cv_calibration.h"
#include "ep/monodomain.h"
#include "tetmesh/structured.h"
#include "test_support.h"

namespace proheart {
namespace {

TEST(AlievPanfilov, ApdMatchesScipyAndUnits) {
  AlievPanfilovParams p;
  const double apd = apd50_model_units(p);
  const auto r = test::run_python(R"(
import numpy as np
from scipy.integrate import solve_ivp
k, a, eps = 8.0, 0.15, 0.01
f = lambda t, y: [k*y[0]*(1-y[0])*(y[0]-a) - y[0]*y[1], -eps*(k*y[0]*(y[0]-a-1) + y[1])]
up = lambda t, y: y[0] - 0.5
up.direction = 1
dn = lambda t, y: y[0] - 0.5
dn.direction = -1
s = solve_ivp(f, [0, 1000], [0.3, 0.0], events=[up, dn], rtol=1e-10, atol=1e-12, method='DOP853')
print(s.t_events[1][0] - s.t_events[0][0])
)");
  ASSERT_EQ(r.status, 0) << r.output;
  const double apd_scipy = std::stod(r.output);
  std::printf("  0D APD50: proheart %.4f, scipy %.4f model units\n", apd, apd_scipy);
  EXPECT_NEAR(apd, apd_scipy, 1e-3 * apd_scipy);
  EXPECT_NEAR(apd, 124.8, 0.5);  // DESIGN.md's figure
  EXPECT_NEAR(ms_per_unit_for_apd(p, 300.0), 300.0 / apd_scipy, 1e-3);
  // c = sqrt(k d0 / 2)(1 - 2a) = 1.4 sqrt(d0) for k = 8, a = 0.15, and its inverse.
  EXPECT_NEAR(bistable_front_speed(p, 2.0), 1.4 * std::sqrt(2.0), 1e-12);
  const double d0 = d0_for_front_speed(p, 0.6, 2.4);
  EXPECT_NEAR(bistable_front_speed(p, d0) / 2.4, 0.6, 1e-12);
  EXPECT_THROW(ms_per_unit_for_apd(p, -1), InputError);
}

MonodomainParams model_units(EpScheme s, double dt_units) {
  MonodomainParams p;
  p.units.ms_per_unit = 1.0;  // work in model units: cv in mm per model unit
  p.scheme = s;
  p.dt_ms = dt_units;
  p.conductivity.d0 = 1.0;
  p.conductivity.r = 0.25;
  return p;
}

TEST(Monodomain, PlanarFrontSpeedConvergesToBistableValue) {
  const AlievPanfilovParams ap;
  const double c = bistable_front_speed(ap, 1.0);
  std::printf("  planar front on a 1-cell slab, d0 = 1: analytic c = %.4f mm/unit\n", c);
  std::printf("  %-14s %7s %8s %9s %8s\n", "scheme", "h (mm)", "dt", "cv", "error");
  double prev = 1e9, last_err = 1;
  for (double h : {0.4, 0.2, 0.1, 0.05}) {
    CableParams cp;
    cp.h = h;
    cp.length_mm = 16;
    cp.ep = model_units(EpScheme::rk4, 1);
    // Half the RK4 bound of this mesh: lambda ~ 12 d0 / h^2 for this slab.
    const double lam = 12.0 / (h * h) + reaction_stiffness_bound(ap);
    cp.ep.dt_ms = std::min(0.02, 0.5 * 2.785 / lam);
    const auto m = measure_cable_cv(cp);
    ASSERT_FALSE(m.blocked) << "h = " << h;
    const double err = std::abs(m.cv_mm_per_ms - c) / c;
    std::printf("  %-14s %7.3f %8.5f %9.4f %7.2f%%\n", "rk4", h, cp.ep.dt_ms, m.cv_mm_per_ms, 100 * err);
    EXPECT_LT(err, prev);  // converges monotonically
    prev = err;
    last_err = err;
  }
  EXPECT_LT(last_err, 0.03);
  // The remaining ~1% is the recovery variable z at the front: without it (eps = 0) the
  // discrete front approaches the bistable value itself.
  {
    CableParams cp;
    cp.h = 0.05;
    cp.length_mm = 16;
    cp.ep = model_units(EpScheme::strang, 0.02);
    cp.ep.model.eps = 0;
    const auto m = measure_cable_cv(cp);
    const double err = std::abs(m.cv_mm_per_ms - c) / c;
    std::printf("  %-14s %7.3f %8.5f %9.4f %7.2f%%  (eps = 0)\n", "strang", 0.05, 0.02, m.cv_mm_per_ms, 100 * err);
    EXPECT_LT(err, 0.005);
  }
  // Time-step convergence of the implicit schemes at h = 0.05.
  for (EpScheme s : {EpScheme::semi_implicit, EpScheme::strang}) {
    double prev_e = 1e9;
    for (double dt : {0.1, 0.05, 0.02}) {
      CableParams cp;
      cp.h = 0.05;
      cp.length_mm = 16;
      cp.ep = model_units(s, dt);
      const auto m = measure_cable_cv(cp);
      ASSERT_FALSE(m.blocked);
      const double err = std::abs(m.cv_mm_per_ms - c) / c;
      std::printf("  %-14s %7.3f %8.5f %9.4f %7.2f%%\n", scheme_name(s).c_str(), 0.05, dt, m.cv_mm_per_ms,
                  100 * err);
      EXPECT_LT(err, prev_e + 0.002);
      prev_e = err;
    }
    EXPECT_LT(prev_e, 0.03);
  }
}

TEST(Monodomain, AcrossAlongRatioIsSqrtR) {
  CableParams cp;
  cp.h = 0.05;
  cp.length_mm = 12;
  cp.ep = model_units(EpScheme::semi_implicit, 0.02);
  const double along = measure_cable_cv(cp).cv_mm_per_ms;
  cp.across = true;
  const double across = measure_cable_cv(cp).cv_mm_per_ms;
  std::printf("  along %.4f, across %.4f, ratio %.4f (sqrt r = 0.5)\n", along, across, across / along);
  EXPECT_NEAR(across / along, 0.5, 0.5 * 0.03);
}

struct Cable {
  TetMesh mesh;
  StructuredBoxParams bp;
  std::vector<int> left;
};

Cable cable(double L, double h) {
  Cable c;
  c.bp.cells = Vec3i(static_cast<int>(std::lround(L / h)), 1, 1);
  c.bp.spacing = Vec3(L / c.bp.cells.x(), h, h);
  c.mesh = structured_box(c.bp);
  for (Eigen::Index i = 0; i < c.mesh.point_count(); ++i)
    if (c.mesh.points(i, 0) <= 1.0 + 1e-9) c.left.push_back(static_cast<int>(i));
  return c;
}

TEST(Monodomain, RefractorinessBlocksEarlyS2) {
  const Cable c = cable(20, 0.2);
  MonodomainParams p = model_units(EpScheme::semi_implicit, 0.05);
  p.conductivity.r = 1.0;
  const MonodomainSolver solver(c.mesh, p, "cable");
  const double apd = apd50_model_units(p.model);
  const auto far = structured_index(c.bp.cells, c.bp.cells.x(), 0, 0);
  auto beats = [&](double s2) {
    EpRunSettings rs;
    rs.duration_ms = s2 + 60;
    Stimulus s1{"s1", c.left, 0, 2, 1.0, 0, 1};
    Stimulus st2{"s2", c.left, s2, 2, 1.0, 0, 1};
    rs.stimuli = {s1, st2};
    return solver.run(rs).activation_count[far];
  };
  const int early = beats(0.6 * apd), late = beats(2.0 * apd);
  std::printf("  S2 at 0.6 APD: %d activation(s) at the far end; S2 at 2 APD: %d\n", early, late);
  EXPECT_EQ(early, 1);
  EXPECT_EQ(late, 2);
}

TEST(Monodomain, PacingAndScarBlock) {
  const Cable c = cable(20, 0.2);
  MonodomainParams p = model_units(EpScheme::strang, 0.1);
  p.conductivity.r = 1.0;
  const double apd = apd50_model_units(p.model);
  const auto far = structured_index(c.bp.cells, c.bp.cells.x(), 0, 0);
  EpRunSettings rs;
  // Pacing at 2.5 APD: 3 pulses, 3 beats at the far end, each with the 0D APD (+-5%).
  rs.stimuli = {Stimulus{"pace", c.left, 0, 2, 1.0, 2.5 * apd, 3}};
  rs.duration_ms = 2 * 2.5 * apd + 1.5 * apd;
  const auto r = MonodomainSolver(c.mesh, p).run(rs);
  EXPECT_EQ(r.activation_count[far], 3);
  EXPECT_NEAR(r.apd_ms[far], apd, 0.05 * apd);
  // A non-conducting band (tet scale 0) across the cable at x in [9, 11] mm blocks the front.
  p.conductivity.tet_scale.assign(c.mesh.tet_count(), 1.0);
  for (Eigen::Index t = 0; t < c.mesh.tet_count(); ++t) {
    double x = 0;
    for (int a = 0; a < 4; ++a) x += c.mesh.points(c.mesh.tets(t, a), 0) / 4;
    if (x > 9 && x < 11) p.conductivity.tet_scale[t] = 0;
  }
  rs.stimuli = {Stimulus{"s1", c.left, 0, 2, 1.0, 0, 1}};
  rs.duration_ms = 40;
  const auto b = MonodomainSolver(c.mesh, p).run(rs);
  const auto mid = structured_index(c.bp.cells, 40, 0, 0);  // x = 8 mm
  EXPECT_GT(b.activation_ms[mid], 0);
  EXPECT_EQ(b.activation_count[far], 0);
}

TEST(Monodomain, StepAboveExplicitBoundRefused) {
  const Cable c = cable(5, 0.1);
  MonodomainParams p = model_units(EpScheme::rk4, 0.001);
  p.conductivity.r = 1.0;
  const MonodomainSolver ok(c.mesh, p, "cable");
  const double bound = ok.stable_dt_ms(EpScheme::rk4);
  // lambda_max(M^-1 K) of this grid is ~13 d0 / h^2: the bound is ~2.785 / (1300 + 9.4).
  EXPECT_NEAR(bound, 2.785 / (ok.diffusion_spectral_radius() * 1.02 + reaction_stiffness_bound(p.model)), 1e-9);
  EXPECT_GT(ok.diffusion_spectral_radius(), 10 / (0.1 * 0.1));
  EXPECT_LT(ok.diffusion_spectral_radius(), 16 / (0.1 * 0.1));
  p.dt_ms = 1.5 * bound;
  try {
    MonodomainSolver bad(c.mesh, p, "slab.h5");
    FAIL() << "step above the bound accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "dt_ms");
    EXPECT_NE(std::string(e.what()).find("use dt_ms <="), std::string::npos) << e.what();
  }
  p.scheme = EpScheme::forward_euler;
  p.dt_ms = 1.1 * ok.stable_dt_ms(EpScheme::forward_euler);
  EXPECT_THROW(MonodomainSolver(c.mesh, p), InputError);
  p.scheme = EpScheme::semi_implicit;  // reaction explicit: dt < 2 / L
  p.dt_ms = 1.0;
  EXPECT_THROW(MonodomainSolver(c.mesh, p), InputError);
  p.scheme = EpScheme::strang;  // unconditionally stable
  EXPECT_NO_THROW(MonodomainSolver(c.mesh, p));
}

TEST(Monodomain, BlowUpCaughtNeverNaN) {
  const Cable c = cable(5, 0.25);
  // Every scheme and implicit solver: the runaway (or the NaN it makes inside a Strang reaction
  // step, before the linear solve) is caught and reported. This one is the stimulus's (it alone
  // raises u by 1e9): the message names it and says a smaller step does not help (it used to
  // blame the step, issue 13).
  struct Case { EpScheme s; EpLinearSolver l; double dt; };
  for (const Case k : {Case{EpScheme::forward_euler, EpLinearSolver::cg, 0.005},
                       Case{EpScheme::semi_implicit, EpLinearSolver::cg, 0.005},
                       Case{EpScheme::strang, EpLinearSolver::cg, 0.005}, Case{EpScheme::strang, EpLinearSolver::cholmod, 0.005},
                       Case{EpScheme::strang, EpLinearSolver::cg, 0.5}, Case{EpScheme::strang, EpLinearSolver::cholmod, 0.5}}) {
    MonodomainParams p = model_units(k.s, k.dt);
    p.linear_solver = k.l;
    p.conductivity.r = 1.0;
    const MonodomainSolver solver(c.mesh, p, "cable");
    EpRunSettings rs;
    rs.duration_ms = 5;
    rs.stimuli = {Stimulus{"huge", c.left, 0, 1, 1e9, 0, 1}};  // drives u to runaway
    try {
      solver.run(rs);
      ADD_FAILURE() << "runaway not detected: " << scheme_name(k.s);
    } catch (const NumericalError& e) {
      const std::string w = e.what();
      std::printf("  %s\n", w.c_str());
      EXPECT_NE(w.find("stimulus huge"), std::string::npos) << w;
      EXPECT_NE(w.find("(t = "), std::string::npos) << w;
      EXPECT_NE(w.find("a smaller step does not help"), std::string::npos) << w;
    }
  }
}

TEST(Monodomain, ZeroFibreAndSliver) {
  Cable c = cable(4, 0.25);
  MonodomainParams p = model_units(EpScheme::semi_implicit, 0.05);
  p.conductivity.fibres = Points::Zero(c.mesh.tet_count(), 3);
  p.conductivity.fibres.col(0).setOnes();
  p.conductivity.fibres.row(5).setZero();
  try {
    MonodomainSolver s(c.mesh, p, "heart.h5");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "fibres[5]");
  }
  p.conductivity.fibres.row(5) << 1, 0, 0;
  // Squash one interior-top node to make slivers: accepted, the bound drops, the run stays finite.
  MonodomainParams pe = p;
  pe.scheme = EpScheme::rk4;
  pe.dt_ms = 0.001;
  const double regular = MonodomainSolver(c.mesh, pe).stable_dt_ms(EpScheme::rk4);
  const auto v = structured_index(c.bp.cells, 8, 1, 1);
  c.mesh.points(v, 2) = 0.25 * 0.02;  // nearly onto the bottom face
  c.mesh.points(v, 1) = 0.25 * 0.98;
  const MonodomainSolver sliver(c.mesh, p, "sliver");
  const double reduced = sliver.stable_dt_ms(EpScheme::rk4);
  std::printf("  RK4 bound: regular %.5f, with slivers %.5f model units\n", regular, reduced);
  EXPECT_LT(reduced, 0.5 * regular);
  EpRunSettings rs;
  rs.duration_ms = 20;
  rs.stimuli = {Stimulus{"s1", c.left, 0, 2, 1.0, 0, 1}};
  const auto r = sliver.run(rs);
  EXPECT_LT(r.max_abs_u, 1.5);
  const auto far = structured_index(c.bp.cells, c.bp.cells.x(), 0, 0);
  EXPECT_GT(r.activation_ms[far], 0);
}

TEST(CvCalibration, FineApproachesAnalyticCoarseIsLarger) {
  CvCalibrationParams cp;
  cp.target_cv_mm_per_ms = 0.6;
  cp.ep.units.ms_per_unit = 2.4;
  cp.ep.conductivity.r = 0.25;
  cp.ep.scheme = EpScheme::strang;
  cp.ep.dt_ms = 0.05;
  cp.h = 0.05;
  const auto fine = calibrate_conduction(cp);
  cp.h = 1.5;
  cp.target_cv_across_mm_per_ms = 0.3;
  const auto coarse = calibrate_conduction(cp);
  std::printf("  analytic d0 %.4f; h 0.05: d0 %.4f (cv %.4f); h 1.5: d0 %.4f r %.4f (cv %.4f / %.4f)\n",
              fine.d0_analytic, fine.d0, fine.cv_along, coarse.d0, coarse.r, coarse.cv_along, coarse.cv_across);
  EXPECT_NEAR(fine.d0, fine.d0_analytic, 0.05 * fine.d0_analytic);
  EXPECT_GT(coarse.d0, 1.1 * fine.d0);
  EXPECT_NEAR(coarse.cv_along, 0.6, 0.6 * 0.01);
  EXPECT_NEAR(coarse.cv_across, 0.3, 0.3 * 0.01);
}

// At a mean edge of 2 mm the seed's r = 0.25 makes the front across the fibres far slower than its
// continuous cv sqrt(r) (or blocks it, on coarser meshes); the calibration raises r until the
// transverse cable front runs at its target, and independent cable runs with the calibrated
// d0, r measure both targets again.
TEST(CvCalibration, CoarseMeshReachesAlongAndAcrossTargets) {
  CvCalibrationParams cp;
  cp.target_cv_mm_per_ms = 0.6;
  cp.target_cv_across_mm_per_ms = 0.3;
  cp.ep.units.ms_per_unit = 2.4;
  cp.ep.conductivity.r = 0.25;
  cp.ep.scheme = EpScheme::strang;
  cp.ep.dt_ms = 0.25;
  cp.h = 2.0;
  const auto cal = calibrate_conduction(cp);
  CableParams c;
  c.h = cable_cell_for_mean_edge(2.0);
  c.ep = cp.ep;
  c.ep.conductivity.d0 = cal.d0;
  c.ep.conductivity.r = cal.r;
  const auto along = measure_cable_cv(c);
  c.across = true;
  const auto across = measure_cable_cv(c);
  c.ep.conductivity.r = 0.25;
  const auto across_seed_r = measure_cable_cv(c);
  std::printf("  mean edge 2 mm: d0 %.4f (analytic %.4f), r %.4f, cv %.4f / %.4f mm/ms in %d cable runs; r 0.25 across: %s\n",
              cal.d0, cal.d0_analytic, cal.r, along.cv_mm_per_ms, across.cv_mm_per_ms, cal.iterations,
              across_seed_r.blocked ? "blocked" : std::to_string(across_seed_r.cv_mm_per_ms).c_str());
  EXPECT_NEAR(along.cv_mm_per_ms, 0.6, 0.6 * cp.rel_tol + 1e-12);
  EXPECT_NEAR(across.cv_mm_per_ms, 0.3, 0.3 * cp.rel_tol + 1e-12);
  EXPECT_TRUE(across_seed_r.blocked || across_seed_r.cv_mm_per_ms < 0.3);
  EXPECT_GT(cal.r, 0.25);
  EXPECT_LE(cal.r, 1.0);
  // An unreachable transverse target (faster than along) is refused up front.
  cp.target_cv_across_mm_per_ms = 0.7;
  EXPECT_THROW(calibrate_conduction(cp), InputError);
}

}  // namespace
}  // namespace proheart
