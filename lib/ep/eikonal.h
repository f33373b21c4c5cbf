#pragma once
// Anisotropic eikonal activation on P1 tetrahedra:  sqrt(grad T^T V grad T) = 1, with the
// velocity tensor V = cv^2 (r_v I + (1 - r_v) f f^T) per tet (cv along the fibre f in mm/ms,
// cv * sqrt(r_v) across it). Solved by a label-correcting fast-marching method: a heap of
// tentative times, and the local tet solver (vertex, edge and face updates with the metric
// V^-1, exact for linear T on the face) re-run for the neighbours of each node popped, until no
// time decreases by more than 1e-9 ms. Nodes only reached through tets of zero speed stay
// unreached (-1). Cost: O(#N log #N) heap work plus ~72 local solves per pop (the tets around
// a node); no allocation in the loop.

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
