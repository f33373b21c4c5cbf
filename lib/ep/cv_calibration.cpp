#include "ep/cv_calibration.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/log.h"
#include "tetmesh/structured.h"

namespace proheart {

CableMeasurement measure_cable_cv(const CableParams& cp) {
  PROHEART_REQUIRE(cp.h > 0 && std::isfinite(cp.h), "cv calibration", "h", "must be > 0 mm");
  const double L = cp.length_mm > 0 ? cp.length_mm : std::max(40 * cp.h, 20.0);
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
  // Run until the front, at half the continuous speed, would have crossed the cable.
  const double c_model = bistable_front_speed(ep.model, ep.conductivity.d0 * (cp.across ? ep.conductivity.r : 1.0));
  EpRunSettings rs;
  rs.duration_ms = (4.0 + 2.0 * L / std::max(c_model, 1e-6)) * ep.units.ms_per_unit;
  // No longer than most of an action potential (a re-excited end would confuse the timing).
  if (ep.model.eps > 0)
    rs.duration_ms = std::min(rs.duration_ms, (0.8 * apd50_model_units(ep.model) + 4) * ep.units.ms_per_unit);
  rs.stimuli = {s};
  const EpResult r = solver.run(rs);
  const int i1 = bp.cells.x() / 3, i2 = 2 * bp.cells.x() / 3;
  const auto n1 = structured_index(bp.cells, i1, 0, 0), n2 = structured_index(bp.cells, i2, 0, 0);
  CableMeasurement m;
  m.front_ms = rs.duration_ms;
  const auto nend = structured_index(bp.cells, bp.cells.x(), 0, 0);
  if (r.activation_ms[n1] < 0 || r.activation_ms[n2] < 0 || r.activation_ms[nend] < 0) {
    m.blocked = true;
    return m;
  }
  m.cv_mm_per_ms = (mesh.points(n2, 0) - mesh.points(n1, 0)) / (r.activation_ms[n2] - r.activation_ms[n1]);
  return m;
}

CvCalibrationResult calibrate_conduction(const CvCalibrationParams& p) {
  PROHEART_REQUIRE(p.target_cv_mm_per_ms > 0, "cv calibration", "target_cv", "must be > 0 mm/ms");
  CvCalibrationResult R;
  R.d0_analytic = d0_for_front_speed(p.ep.model, p.target_cv_mm_per_ms, p.ep.units.ms_per_unit);
  CableParams cp;
  cp.h = p.h;
  cp.ep = p.ep;
  cp.ep.conductivity.d0 = R.d0_analytic;  // start from the continuous value
  // Along: fixed-point on cv ~ sqrt(d0); a blocked front doubles d0.
  auto solve = [&](bool across, double target, double& value, double& cv) {
    for (int it = 0; it < p.max_iterations; ++it) {
      ++R.iterations;
      cp.across = across;
      if (across) cp.ep.conductivity.r = value;
      else cp.ep.conductivity.d0 = value;
      const CableMeasurement m = measure_cable_cv(cp);
      PROHEART_DEBUG("cv calibration (" << (across ? "across" : "along") << "): h " << p.h << " value "
                                         << value << " -> cv " << m.cv_mm_per_ms << (m.blocked ? " (blocked)" : ""));
      if (m.blocked) {
        value *= 2.0;
        if (across) value = std::min(value, 1.0);
        continue;
      }
      cv = m.cv_mm_per_ms;
      if (std::abs(cv - target) <= p.rel_tol * target) return;
      double next = value * (target / cv) * (target / cv);
      if (across) next = std::min(next, 1.0);
      value = next;
    }
    throw InputError("cv calibration", across ? "target_cv_across" : "target_cv",
                     "no conductivity reached the target velocity within " +
                         std::to_string(p.max_iterations) + " cable runs at h = " + std::to_string(p.h) +
                         " mm (front blocked or too slow: refine the mesh or use the eikonal model)");
  };
  double d0 = cp.ep.conductivity.d0;
  solve(false, p.target_cv_mm_per_ms, d0, R.cv_along);
  cp.ep.conductivity.d0 = d0;
  R.d0 = d0;
  double r = p.ep.conductivity.r;
  if (p.target_cv_across_mm_per_ms > 0) {
    const double ratio = p.target_cv_across_mm_per_ms / p.target_cv_mm_per_ms;
    r = std::clamp(ratio * ratio, 1e-4, 1.0);
    solve(true, p.target_cv_across_mm_per_ms, r, R.cv_across);
  } else {
    cp.across = true;
    cp.ep.conductivity.r = r;
    R.cv_across = measure_cable_cv(cp).cv_mm_per_ms;
  }
  R.r = r;
  return R;
}

}  // namespace proheart
