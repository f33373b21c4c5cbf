#pragma once
// Conduction-velocity calibration (after openCARP's tuneCV): a coarse P1 mesh slows (or
// blocks) the ~1 mm wide upstroke of the model, so the conductivity that gives a target
// velocity depends on the edge length h and the time step. For a given (h, scheme, dt) a cable
// (a 1-cell-thick strip of structured tets, tetmesh/structured.h) is simulated and d0 (then r)
// is iterated as d0 <- d0 (cv_target / cv_measured)^2 (cv ~ sqrt(d0)) until within tolerance.

#include <string>

#include "ep/monodomain.h"

namespace proheart {

struct CableParams {
  double h = 0.5;            ///< edge length of the cable's cells (mm)
  double length_mm = 0;      ///< cable length (mm); 0: max(40 h, 20 mm)
  bool across = false;       ///< fibres across the cable (measures the transverse velocity)
  MonodomainParams ep;       ///< model, units, d0/r, scheme, dt (fibres/scale are set here)
};

struct CableMeasurement {
  double cv_mm_per_ms = 0;   ///< velocity between 1/3 and 2/3 of the cable (0 if blocked)
  bool blocked = false;      ///< the front did not reach the far end
  double front_ms = 0;       ///< simulated time used
};

/// Stimulates the x = 0 end of the cable and measures the front speed (mm/ms) from the
/// activation times of the centre-line nodes at 1/3 and 2/3 of the length.
CableMeasurement measure_cable_cv(const CableParams& params);

struct CvCalibrationParams {
  double h = 0.5;                  ///< mesh edge length (mm)
  double target_cv_mm_per_ms = 0.6;   ///< along fibres (mm/ms)
  double target_cv_across_mm_per_ms = 0;  ///< across fibres (mm/ms); 0 = keep r
  MonodomainParams ep;             ///< scheme, dt, units, model, initial d0 and r
  double rel_tol = 0.005;          ///< stop when |cv - target| <= rel_tol * target
  int max_iterations = 12;
};

struct CvCalibrationResult {
  double d0 = 0;             ///< calibrated d0 (mm^2 per model unit)
  double r = 0;              ///< calibrated ratio
  double cv_along = 0, cv_across = 0;  ///< velocities measured with them (mm/ms)
  double d0_analytic = 0;    ///< d0 of the continuous bistable front for the target
  int iterations = 0;
};

/// Throws InputError if the target cannot be reached (front blocked at every tried d0).
CvCalibrationResult calibrate_conduction(const CvCalibrationParams& params);

}  // namespace proheart
