#pragma once
// Conduction-velocity calibration (after openCARP's tuneCV): a coarse P1 mesh slows (or
// blocks) the ~1 mm wide upstroke of the model, so the conductivity that gives a target
// velocity depends on the edge length h and the time step. For a given (h, scheme, dt) a cable
// (a 1-cell-thick strip of structured tets, tetmesh/structured.h) is simulated with the fibre
// along it (the front sees D = d0) and across it (D = d0 r), and each D is searched in a bracket
// (cv increases with D, and is 0 below the block threshold of the mesh) until the target is met.
//
// Why the transverse target needs its own search, and what the old "0 mm/ms across" was: the
// transverse front sees D = d0 r, and on a coarse mesh it is much slower than the continuous
// cv sqrt(r), or pinned (blocked) once D / h^2 falls below the lattice's propagation threshold.
// On 2 mm cells with d0 calibrated along and the seed's r = 0.25 the cable front across the
// fibres ran at about 0.2 mm/ms instead of 0.3: it was not blocked, but the former cable run
// (80 mm, cut at 0.8 APD) ended before the front reached the far end and reported "blocked".
// On the sample heart mesh (mean edge 3.9 mm) r = 0.25 does block. The search raises r until
// the coarse front moves at the target, for 0.6 / 0.3 mm/ms: r = 0.37 (d0 1.42 mm^2/unit) at a
// mean edge of 2 mm (Strang, dt 0.25 ms), 0.48 (d0 2.07) at 3.9 mm (RK4, dt 0.15 ms), against
// the continuous (cv_across / cv_along)^2 = 0.25 and d0 1.06, which it approaches as h
// shrinks (0.34 at 1.5 mm; tests/ep/test_ep_model.cpp, scripts/bench/results/ep.md).

#include <string>

#include "ep/monodomain.h"

namespace proheart {

/// Mean edge length of the Kuhn-split structured tets divided by their cell size:
/// (3 + 2 sqrt 2 + sqrt 3) / 6 (three axis edges, two face diagonals, one body diagonal).
inline constexpr double kStructuredMeanEdgePerCell = 1.2601217;

/// Cell size (mm) of a cable whose tets have mean edge length `mean_edge_mm`.
inline double cable_cell_for_mean_edge(double mean_edge_mm) { return mean_edge_mm / kStructuredMeanEdgePerCell; }

struct CableParams {
  double h = 0.5;            ///< size of the cable's cubic cells (mm; their tets' mean edge is 1.26 h)
  double length_mm = 0;      ///< cable length (mm); 0: max(20 h, 20 mm)
  bool across = false;       ///< fibres across the cable (measures the transverse velocity)
  MonodomainParams ep;       ///< model, units, d0/r, scheme, dt (fibres/scale are set here)
};

struct CableMeasurement {
  double cv_mm_per_ms = 0;   ///< velocity between 1/3 and 2/3 of the cable (0 if blocked)
  bool blocked = false;      ///< the front did not reach the far end
  double front_ms = 0;       ///< simulated time used (ms; the run stops when the far end fires)
};

/// Stimulates the x = 0 end of the cable and measures the front speed (mm/ms) from the
/// activation times of the centre-line nodes at 1/3 and 2/3 of the length.
CableMeasurement measure_cable_cv(const CableParams& params);

struct CvCalibrationParams {
  /// Mean tet edge length of the mesh to calibrate for (mm); the cables get cells of
  /// cable_cell_for_mean_edge(h), so that their tets have the same mean edge.
  double h = 0.5;
  double target_cv_mm_per_ms = 0.6;   ///< along fibres (mm/ms)
  double target_cv_across_mm_per_ms = 0;  ///< across fibres (mm/ms); 0 = keep r
  MonodomainParams ep;             ///< scheme, dt, units, model, initial d0 and r
  double rel_tol = 0.005;          ///< stop when |cv - target| <= rel_tol * target
  int max_iterations = 16;     ///< cable runs per direction
};

struct CvCalibrationResult {
  double d0 = 0;             ///< calibrated d0 (mm^2 per model unit)
  double r = 0;              ///< calibrated ratio
  double cv_along = 0, cv_across = 0;  ///< velocities measured with them (mm/ms)
  double d0_analytic = 0;    ///< d0 of the continuous bistable front for the target
  int iterations = 0;        ///< cable runs (both directions)
};

/// Throws InputError (field "target_cv" or "target_cv_across") if the target cannot be reached
/// (the front blocked or too slow at every diffusivity tried, up to r = 1 across).
CvCalibrationResult calibrate_conduction(const CvCalibrationParams& params);

}  // namespace proheart
