#include "ep/cv_calibration.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/log.h"
#include "tetmesh/structured.h"

namespace proheart {

CableMeasurement measure_cable_cv(const CableParams& cp) {
  PROHEART_REQUIRE(cp.h > 0 && std::isfinite(cp.h), "cv calibration", "h", "must be > 0 mm");
  const double L = cp.length_mm > 0 ? cp.length_mm : std::max(20 * cp.h, 20.0);
  StructuredBoxParams bp;
  bp.cells = Vec3i(std::max(3, static_cast<int>(std::lround(L / cp.h))), 1, 1);
  bp.spacing = Vec3(L / bp.cells.x(), cp.h, cp.h);
  const TetMesh mesh = structured_box(bp);
  MonodomainParams ep = cp.ep;
  ep.conductivity.fibres.resize(mesh.tet_count(), 3);
  const Vec3 f = cp.across ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) ep.conductivity.fibres.row(t) = f.transpose();
  ep.conductivity.tet_scale.clear();
  const MonodomainSolver solver(mesh, ep, "cable");
  // Stimulate the first ~ max(1 mm, 2 cells) of the cable.
  Stimulus s;
  s.name = "cable end";
  const double stim_len = std::max(1.0, 2.0 * bp.spacing.x());
  for (Eigen::Index i = 0; i < mesh.point_count(); ++i)
    if (mesh.points(i, 0) <= stim_len + 1e-9) s.nodes.push_back(static_cast<int>(i));
  s.duration_ms = 2.0 * ep.units.ms_per_unit;
  s.amplitude = 1.0;
  // Long enough for a front at a sixth of the continuous speed (coarse meshes are slower); the
  // run stops as soon as the far end activates.
  const double c_model = bistable_front_speed(ep.model, ep.conductivity.d0 * (cp.across ? ep.conductivity.r : 1.0));
  EpRunSettings rs;
  rs.duration_ms = (4.0 + 6.0 * L / std::max(c_model, 1e-6)) * ep.units.ms_per_unit;
  rs.stimuli = {s};
  rs.stop_when_activated = {static_cast<int>(structured_index(bp.cells, bp.cells.x(), 0, 0))};
  const EpResult r = solver.run(rs);
  const int i1 = bp.cells.x() / 3, i2 = 2 * bp.cells.x() / 3;
  const auto n1 = structured_index(bp.cells, i1, 0, 0), n2 = structured_index(bp.cells, i2, 0, 0);
  CableMeasurement m;
  m.front_ms = static_cast<double>(r.steps) * ep.dt_ms;
  const auto nend = structured_index(bp.cells, bp.cells.x(), 0, 0);
  if (r.activation_ms[n1] < 0 || r.activation_ms[n2] < 0 || r.activation_ms[nend] < 0) {
    m.blocked = true;
    return m;
  }
  m.cv_mm_per_ms = (mesh.points(n2, 0) - mesh.points(n1, 0)) / (r.activation_ms[n2] - r.activation_ms[n1]);
  return m;
}

namespace {

// Finds the diffusivity D (> 0, <= d_max) whose cable velocity is `target` (mm/ms), cv(D)
// increasing (0 when the front is blocked: a coarse P1 mesh stops a front whose upstroke it
// cannot resolve once D / h^2 falls below a threshold). A bracket [lo, hi] (lo slow or blocked,
// hi fast) is grown from the start value by cv ~ sqrt(D) steps (doubling past a block), then
// narrowed by interpolation of log cv against log D between measured ends (bisection in log D
// next to a blocked end). `measure(D)` returns the cable measurement.
template <class F>
double solve_diffusivity(F&& measure, double start, double d_max, double target, double rel_tol, int max_runs,
                         int& runs, double& cv_out, const char* field, double h) {
  double lo = 0, cv_lo = 0, hi = 0, cv_hi = 0;  // lo/hi = 0: not found yet
  double D = std::min(start, d_max);
  for (int it = 0; it < max_runs; ++it) {
    ++runs;
    const CableMeasurement m = measure(D);
    const double cv = m.blocked ? 0.0 : m.cv_mm_per_ms;
    PROHEART_DEBUG("cv calibration (" << field << "): h " << h << " D " << D << " -> cv " << cv
                                      << (m.blocked ? " (blocked)" : ""));
    if (cv > 0 && std::abs(cv - target) <= rel_tol * target) {
      cv_out = cv;
      return D;
    }
    if (cv < target) lo = D, cv_lo = cv;
    else hi = D, cv_hi = cv;
    double next;
    if (hi == 0) {
      if (lo >= d_max) break;  // even the largest allowed D is too slow
      next = cv > 0 ? D * std::max(1.05, std::min(4.0, (target / cv) * (target / cv))) : 2.0 * D;
      next = std::min(next, d_max);
    } else if (lo == 0) {
      next = D * std::min(0.95, std::max(0.25, (target / cv) * (target / cv)));
    } else if (cv_lo > 0) {
      // cv ~ D^alpha between the ends.
      const double alpha = std::log(cv_hi / cv_lo) / std::log(hi / lo);
      next = lo * std::exp(std::log(target / cv_lo) / std::max(alpha, 1e-3));
      // Keep away from the ends (regula falsi stalls otherwise).
      const double l = std::log(lo), u = std::log(hi), x = std::log(next);
      next = std::exp(std::clamp(x, l + 0.05 * (u - l), u - 0.05 * (u - l)));
    } else {
      next = std::sqrt(lo * hi);  // next to the block threshold: bisection in log D
    }
    D = next;
  }
  throw InputError("cv calibration", field,
                   "no conductivity gives " + std::to_string(target) + " mm/ms within " +
                       std::to_string(max_runs) + " cable runs at h = " + std::to_string(h) +
                       " mm (the front is blocked or too slow even at the largest diffusivity tried, " +
                       std::to_string(hi > 0 ? hi : lo) +
                       "): refine the mesh, lower the target or use the eikonal model");
}

}  // namespace

CvCalibrationResult calibrate_conduction(const CvCalibrationParams& p) {
  PROHEART_REQUIRE(p.target_cv_mm_per_ms > 0, "cv calibration", "target_cv", "must be > 0 mm/ms");
  PROHEART_REQUIRE(p.target_cv_across_mm_per_ms >= 0 && p.target_cv_across_mm_per_ms <= p.target_cv_mm_per_ms,
                   "cv calibration", "target_cv_across",
                   "must be in [0, target_cv] (0: keep r), got " << p.target_cv_across_mm_per_ms);
  CvCalibrationResult R;
  R.d0_analytic = d0_for_front_speed(p.ep.model, p.target_cv_mm_per_ms, p.ep.units.ms_per_unit);
  PROHEART_REQUIRE(p.h > 0 && std::isfinite(p.h), "cv calibration", "h", "mean edge length must be > 0 mm, got " << p.h);
  CableParams cp;
  cp.h = cable_cell_for_mean_edge(p.h);
  cp.ep = p.ep;
  // Along the fibre the cable's front sees D = d0; across it D = d0 r. The two are independent
  // 1D problems: d0 first, then r = D_across / d0.
  cp.across = false;
  cp.ep.conductivity.r = 1.0;
  R.d0 = solve_diffusivity(
      [&](double D) {
        cp.ep.conductivity.d0 = D;
        return measure_cable_cv(cp);
      },
      R.d0_analytic, 1e3 * R.d0_analytic, p.target_cv_mm_per_ms, p.rel_tol, p.max_iterations, R.iterations,
      R.cv_along, "target_cv", p.h);
  cp.ep.conductivity.d0 = R.d0;
  cp.across = true;
  if (p.target_cv_across_mm_per_ms > 0) {
    const double ratio = p.target_cv_across_mm_per_ms / p.target_cv_mm_per_ms;
    const double D = solve_diffusivity(
        [&](double Dx) {
          cp.ep.conductivity.r = Dx / R.d0;
          return measure_cable_cv(cp);
        },
        R.d0 * ratio * ratio, R.d0, p.target_cv_across_mm_per_ms, p.rel_tol, p.max_iterations, R.iterations,
        R.cv_across, "target_cv_across", p.h);
    R.r = D / R.d0;
  } else {
    R.r = p.ep.conductivity.r;
    cp.ep.conductivity.r = R.r;
    const CableMeasurement m = measure_cable_cv(cp);
    R.cv_across = m.blocked ? 0.0 : m.cv_mm_per_ms;
    ++R.iterations;
  }
  return R;
}

}  // namespace proheart
