#pragma once
// The phantom's exact boundary surfaces as triangle meshes at any time, and the distance from a
// point to them.
//
// The meshes sample the analytic surfaces: every vertex lies exactly on the analytic surface
// (an ED surface point carried by the exact forward map), and the triangles are chords, so the
// mesh deviates from the true surface by the chord error, about edge^2 / (8 radius): 0.006 mm
// for 1 mm edges on a 20 mm radius. The crease where the RV free wall meets the LV epicardium is
// not followed by the epi grid (its error there is about the edge length times the crease angle);
// the RV cavity's tips at the base are exact vertices.

#include <vector>

#include "phantom/phantom.h"
#include "surface/tri_mesh.h"
#include "surface/triangle_distance.h"

namespace proheart {

struct PhantomMeshParams {
  /// Target edge length (mm) of the surface triangles at ED, > 0.
  double edge_mm = 1.0;
};

/// The boundary of the myocardium, split into named parts, plus the two cavity caps.
/// Orientation: lv_endo, rv_endo, epi and base point OUT OF THE MYOCARDIUM (as in the heart model:
/// lv_endo's normals point into the LV cavity); together they close the myocardium exactly
/// (coincident vertices are bitwise equal). lv_cap and rv_cap are the base-plane discs that
/// close each cavity, oriented along +long axis (out of the cavity), so flip(lv_endo) + lv_cap
/// is the closed LV cavity with positive signed volume.
struct PhantomSurfaces {
  TriMesh lv_endo, rv_endo, epi, base;
  TriMesh lv_cap, rv_cap;
};

/// The surfaces at time t (ms), world mm.
PhantomSurfaces phantom_surfaces(const Phantom& ph, double t_ms, const PhantomMeshParams& params = {});

/// The faces of `m` with reversed orientation.
TriMesh flipped(const TriMesh& m);
/// Concatenation of meshes (vertices are not merged).
TriMesh concatenate(const std::vector<const TriMesh*>& parts);
/// Merges bitwise-equal vertices (for topology checks of concatenated parts).
TriMesh merge_identical_vertices(const TriMesh& m);

/// The closed LV (rv = false) or RV cavity, outward from the cavity: flip(endo) + cap.
TriMesh phantom_cavity_surface(const PhantomSurfaces& s, bool rv);
/// The closed myocardium boundary lv_endo + rv_endo + epi + base (vertices merged).
TriMesh phantom_myocardium_surface(const PhantomSurfaces& s);

/// Distance from world points to the exact myocardium boundary (lv_endo, rv_endo, epi, base) at
/// time t: a TriangleDistance over the surfaces meshed at `edge_mm` (default 0.5 mm: chord error
/// below 0.002 mm away from the RV insertion crease).
class PhantomBoundaryDistance {
 public:
  PhantomBoundaryDistance(const Phantom& ph, double t_ms, double edge_mm = 0.5);
  double operator()(const Vec3& x_world) const { return dist_.distance(x_world); }

 private:
  TriangleDistance dist_;
};

}  // namespace proheart
