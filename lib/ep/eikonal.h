#pragma once
// Anisotropic eikonal activation on P1 tetrahedra:  sqrt(grad T^T V grad T) = 1, with the
// velocity tensor V = cv^2 (r_v I + (1 - r_v) f f^T) per tet (cv along the fibre f in mm/ms,
// cv * sqrt(r_v) across it). Solved by a label-correcting fast-marching method: a heap of
// tentative times, and the local tet solver (vertex, edge and face updates with the metric
// V^-1, exact for linear T on the face) re-run for the neighbours of each node popped, until no
// time decreases by more than 1e-9 ms. Nodes only reached through tets of zero speed stay
// unreached (-1). Cost: O(#N log #N) heap work plus ~72 local solves per pop (the tets around
// a node); no allocation in the loop.
//
// Eikonal-diffusion correction (curvature_mm2_per_ms = d > 0), after Colli Franzone & Guerri's
// eikonal-diffusion equation:  sqrt(grad T^T V grad T) = 1 + div(D grad T),  D = d V / cv^2,
// with no-flux boundaries (n . D grad T = 0, as the monodomain model's): a front slows where it
// is convex (near small sites, c ~ cv - d kappa) and speeds up where it is concave. One
// correction pass: the plain map, then per node L = div(D grad T) of that map (P1, lumped mass;
// the boundary term left out, which is the no-flux condition; L = 0 on the sources, whose times
// are imposed), each tet's speed divided by 1 + L (the mean of its vertices, clamped to
// [0.5, 3]), marched again. It doubles the cost (one more march). A second pass is not offered:
// the discrete L of a corrected map is noisy at the mesh scale and the fixed point diverges
// (a point source on a structured 0.75 mm mesh: the delay goes negative after two passes).
// Exact for planar fronts (L = 0 for linear T, walls included); for a point source the extra
// delay 2 d / cv^2 ln(r2 / r1) within 25% (19% low on a 0.5 mm structured mesh:
// tests/ep/test_eikonal_curvature.cpp). On the sample
// heart (35k tets, 3.9 mm) against the calibrated Aliev-Panfilov map, from the sites' onsets:
// RMS 7.5 ms plain, 4.5 ms with the continuum d (0.44 mm^2/ms), 3.9 ms with the AP run's
// calibrated d0 (0.86 mm^2/ms, the diffusivity it really has on that mesh), in 0.09-0.13 s
// (scripts/bench/results/ep.md). The default (d = 0) is the plain eikonal.

#include <string>
#include <vector>

#include "tetmesh/tet_mesh.h"

namespace proheart {

struct EikonalSource {
  std::vector<int> nodes;  ///< nodes activated at `time_ms`
  double time_ms = 0;
};

struct EikonalParams {
  double cv_mm_per_ms = 0.6;  ///< velocity along the fibre (mm/ms, > 0)
  double r = 0.25;            ///< conductivity ratio: velocity across = cv sqrt(r)
  Points fibres;              ///< #M by 3 unit fibres, or empty (isotropic, r ignored)
  std::vector<double> tet_scale;  ///< #M conductivity multipliers (speed scales as sqrt), or empty
  std::vector<EikonalSource> sources;
  /// Eikonal-diffusion (curvature) correction d (mm^2/ms, >= 0; 0: the plain eikonal): the
  /// along-fibre diffusivity of D = d (r I + (1 - r) f f^T) tet_scale (see above).
  double curvature_mm2_per_ms = 0;
};

struct EikonalResult {
  std::vector<double> activation_ms;  ///< #N activation time (ms), -1 if unreached
  long updates = 0;                   ///< local tet solves done
  long pops = 0;                      ///< heap pops that (re)finalised a node (>= #N reached)
  double wall_ms = 0;
};

/// Throws InputError (naming `source` and the field) for bad fibres, scales, sources or speeds.
EikonalResult eikonal_activation(const TetMesh& mesh, const EikonalParams& params,
                                 const std::string& source = "mesh");

/// Root mean square of a - b (ms) over nodes where both are >= 0; `count` gets their number.
double rms_difference_ms(const std::vector<double>& a, const std::vector<double>& b,
                         long* count = nullptr);

}  // namespace proheart
