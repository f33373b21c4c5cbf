#pragma once
// AHA 17-segment model (Cerqueira et al., Circulation 2002) on a tet mesh.
//
// Levels along the LV axis: basal, mid and apical thirds of the base-to-endocardial-apex length,
// and the apical cap (17) beyond the cavity. Sectors from the RV anterior insertion, counter-
// clockwise seen from the apex: basal and mid levels split the septum (anterior to inferior
// insertion) into two segments and the free wall into four; the apical level has four 90°
// sectors with the septal one centred on the septum. RV free-wall tets get 0: those nearer the
// RV endocardium than the LV endocardium and that see the LV endocardium across the RV cavity
// (within 60° of the RV endocardium's normal into the cavity at the nearest node; a septal tet
// has the LV endocardium behind it), and those farther from the LV endocardium than
// lv_wall_factor median LV wall thicknesses.
//   basal: 1 anterior, 2 anteroseptal, 3 inferoseptal, 4 inferior, 5 inferolateral, 6 anterolateral
//   mid: 7..12 in the same order; apical: 13 anterior, 14 septal, 15 inferior, 16 lateral; 17 apex.

#include <vector>

#include "anatomy/lv_axes.h"
#include "tetmesh/tet_mesh.h"

namespace proheart {

struct AhaParams {
  /// Tets farther from the LV endocardium than this multiple of the median LV wall thickness
  /// are RV free wall (0) whatever their side.
  double lv_wall_factor = 1.6;
};

/// Per-tet AHA segment, 1..17, or 0 for the RV free wall.
std::vector<int> aha_segments(const TetMesh& mesh, const SurfaceMap& surfaces, const LvAxes& axes,
                              const AhaParams& params = {});

/// AHA segment of a point given its level fraction (0 at the base, 1 at the endocardial apex)
/// and its angle (degrees from the anterior insertion, counter-clockwise seen from the apex);
/// `inferior_insertion_deg` is the inferior insertion's angle (120 in the standard model).
int aha_segment_of(double level_fraction, double angle_deg, double inferior_insertion_deg);

}  // namespace proheart
