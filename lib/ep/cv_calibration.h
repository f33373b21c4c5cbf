#pragma once
// Conduction-velocity calibration (after openCARP's tuneCV): a coarse P1 mesh slows (or
// blocks) the ~1 mm wide upstroke of the model, so the conductivity that gives a target
// velocity depends on the edge length h, the time step and the kind of mesh. For a given
// (h, scheme, dt) fronts are simulated with the fibres along them (the front sees d0) and across
// them (d0 r), and each diffusivity is searched in a bracket (cv increases with D, and is 0 below
// the block threshold of the mesh) until the target is met.
//
// Why there is an unstructured slab (CalibrationMesh::unstructured_slab) beside the Kuhn cables.
// The cables calibrate r so that a front across the fibres meets its target on Kuhn-split cubes,
// and it does (0.600 / 0.301 mm/ms on a Kuhn slab); but on the same slab meshed by
// mesh-from-image (CGAL Mesh_3), fibres along x, the default scene's planar fronts run at
// +3.0 % / +41 % (mean edge 3.95 mm), +0.8 % / +28 % (2.66 mm), +0.2 % / +22 % (2.0 mm). The
// cause is numerical, in P1 on coarse tets with anisotropic D = d0 (r I + (1 - r) f f^T). A front
// across the fibres is u = U(n . x) with n . f = 0; the P1 energy of a tet T is
// V_T d0 (r |g_T|^2 + (1 - r) (f . g_T)^2), g_T the gradient of the interpolant on T. Were U
// linear on T, g_T = U' n and the along-fibre term would vanish; but the upstroke is ~1 mm wide
// and the tets 2-4 mm, so the interpolant of U on a tet across the front tilts out of n by a
// fraction of order h U''/U', in a direction set by how the tet's vertices sit. Its fibre
// component (f . g_T)^2 is weighted by d0 (1 - r), two to three times the across diffusivity
// d0 r: the along-fibre conductivity leaks into the front across the fibres, whose effective
// diffusivity is d0 r + d0 (1 - r) kappa_T, kappa_T >= 0 growing with h / front width. On a
// Kuhn-split cube with fibres along an axis the leak is exactly zero: each edge of a Kuhn tet
// steps along one axis only, so the interpolant of U(y) does not vary along x and f . g_T = 0;
// the cables see no leak and calibrate a large r (0.49 at 3.95 mm) for a front that is only
// slowed by the coarse upstroke. Mesh_3's tets have every orientation, so their leak adds to that
// r. Along the fibres the leak is the small d0 r |g_T - (f . g_T) f|^2: the +3 %.
// The slab calibrates on what is simulated: a box meshed by Mesh_3 with mesh-from-image's
// criteria to the model's mean edge (14 h x 14 h x 4 h, ~8,000 tets, meshed in 0.4 s), fronts on
// it measured from its activation map (measure_planar_front_cv); r comes out lower (0.24-0.27 at
// 2-4 mm against the cables' 0.37-0.49) and absorbs the leak. One slab's across velocity varies by
// +-3 % from one realisation (or front direction) to another, so each velocity is the mean of the
// two in-plane front directions and, across, of the in-plane and through-thickness fibres (2 and
// 4 fronts); each velocity depends on both d0 and r on such tets, so the two searches alternate
// until both hold (7-19 measurements of 2 or 4 fronts, 1-2 s). Measured on mesh-from-image slabs of mean edge 2-4 mm,
// fibres along x and at 30 and 60 degrees: along within 1.2 %, across within 3 % on 15 of 16
// slabs and +3.7 % on one (a 4 mm slab is itself +-3 % from the next), ratio within 0.02
// (scripts/bench/results/cv.md, tests/ep/test_unstructured_cv.cpp). A slab twice as large
// (20 h square, 4-5 s) gives the same r within 0.004: the spread is the model's, not the
// calibration's.
// At 5.8 mm it is -7 % / -14 % (the slab is thicker in tets than the model's walls).
// Why the cables stay the default: on the sample heart (LDRB fibres, Durrer sites) the slab makes
// the beat slower, not the cables faster. Total activation time with the default scene, mean edge
// 3.9 / 2.6 / 2.0 mm: slab 227.6 / 220.6 / 212.8 ms, cables 192.8 / 193.1 / 194.2 ms, eikonal
// 188.3 / 173.5 / 171.4 ms; the two calibrations converge on ~196 ms from either side
// (scripts/bench/results/cv.md). So on a heart the planar front across the fibres is not all
// that counts: curved fronts from small sites and walls 2-3 tets thick slow the coarse front
// (more with the slab's lower r), which the cables' too fast planar front happens to offset (our
// reading of these numbers, not yet a measurement against a resolved reference). Until a resolved reference settles the heart, the
// slab is the choice for planar-front work and for meshes where the fronts are near planar.
//
// Why the transverse target needs its own search: the transverse front sees D = d0 r, and on a
// coarse mesh it is much slower than the continuous cv sqrt(r), or pinned (blocked) once D / h^2
// falls below the lattice's propagation threshold (on the cables: r = 0.25 blocks at 3.9 mm).

#include <string>

#include "ep/monodomain.h"

namespace proheart {

/// The meshes the calibration runs its fronts on.
///   unstructured_slab  a box meshed by CGAL Mesh_3 (tetmesh/tetrahedralize.h, the mesher of
///                      mesh-from-image) to the model's mean edge: planar fronts right on the
///                      meshes users make (scene calibration_mesh "slab")
///   kuhn_cable         a 1-cell-thick strip of Kuhn-split cubes (tetmesh/structured.h): planar
///                      fronts right on structured meshes only (see above); the default, for now
///                      (scene calibration_mesh "cable", see above for why)
enum class CalibrationMesh { unstructured_slab, kuhn_cable };
/// "slab" or "cable"; parse_calibration_mesh is its inverse (InputError naming `source` and
/// field "calibration_mesh" otherwise).
std::string calibration_mesh_name(CalibrationMesh m);
CalibrationMesh parse_calibration_mesh(const std::string& name, const std::string& source = "scene");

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

struct SlabParams {
  double mean_edge_mm = 2.0;     ///< mean tet edge length to reach (mm, > 0)
  /// Box size (mm); 0: slab_size_for_mean_edge(mean_edge_mm).
  Vec3 size_mm = Vec3::Zero();
  int seed = 0;                  ///< CGAL's seed (equal seeds, equal slabs)
  double edge_rel_tol = 0.02;    ///< remesh (at most 3 meshings) until the mean edge is this close
};

struct Slab {
  TetMesh mesh;                  ///< the box [0, size] meshed by CGAL Mesh_3
  Vec3 size_mm = Vec3::Zero();
  double mean_edge_mm = 0;       ///< reached mean edge (mm)
  double cell_size_mm = 0;       ///< Mesh_3 cell and facet size that gave it (mm)
  int meshings = 0;
};

/// Default calibration slab for a mean edge h (mm): max(14 h, 10 mm) square, max(4 h, 3 mm) thick
/// (a few tets across, like a ventricular wall meshed at h; about 7,000 tets).
Vec3 slab_size_for_mean_edge(double mean_edge_mm);

/// A box meshed as mesh-from-image meshes a model: CGAL Mesh_3 on a closed surface (the box's 12
/// triangles), facet and cell size c, facet distance min(0.5 mm, c/4) (the tool's 0.5 mm at its
/// default sizes), facet angle 25 degrees, radius-edge 3, perturbation and exudation; c is chosen
/// so that the tets' mean edge is mean_edge_mm (Mesh_3 gives about 1.3 c, refined by
/// remeshing). Throws InputError (field "h") for a non-positive or absurd size.
Slab unstructured_slab(const SlabParams& params);

struct PlanarFrontParams {
  Vec3 axis = Vec3::UnitX();     ///< propagation direction (unit; normalised here)
  /// Nodes with (p - start) . axis below this are stimulated (mm); 0: max(2 mm, mean edge).
  double stimulus_depth_mm = 0;
  /// Nodes whose position along the axis is in [begin, end] (fractions of the extent) enter the
  /// fit of activation time against position.
  double window_begin = 1.0 / 3, window_end = 2.0 / 3;
};

/// Planar-front velocity on any mesh, from its activation map: the nodes at the start of the
/// extent along `front.axis` are stimulated (2 model units at amplitude 1, as the cables), and
/// cv (mm/ms) = 1 / slope of the least-squares line of activation time against position along
/// the axis over the window's nodes. `ep` carries the mesh's fibres. The run stops when every
/// window node has fired; blocked if one has not within 4 + 6 L / c_continuum model units.
CableMeasurement measure_planar_front_cv(const TetMesh& mesh, const MonodomainParams& ep,
                                         const PlanarFrontParams& front = {});

struct CvCalibrationParams {
  /// Mean tet edge length of the mesh to calibrate for (mm); the slab (or the cable's cells,
  /// cable_cell_for_mean_edge(h)) is meshed to the same mean edge.
  double h = 0.5;
  double target_cv_mm_per_ms = 0.6;   ///< along fibres (mm/ms)
  double target_cv_across_mm_per_ms = 0;  ///< across fibres (mm/ms); 0 = keep r
  MonodomainParams ep;             ///< scheme, dt, units, model, initial d0 and r
  CalibrationMesh mesh = CalibrationMesh::kuhn_cable;
  int slab_seed = 0;               ///< unstructured_slab: the mesher's seed
  Vec3 slab_size_mm = Vec3::Zero();  ///< unstructured_slab: box size (mm); 0: slab_size_for_mean_edge(h)
  /// unstructured_slab: slabs averaged over (the k-th's sides scaled by 1 + k/14: another Mesh_3
  /// realisation of the same mean edge). 2 moves the test slabs' velocities by at most 0.5 % at
  /// twice the time: the spread left is the model's own.
  int slabs = 1;
  double rel_tol = 0.005;          ///< stop when |cv - target| <= rel_tol * target
  int max_iterations = 16;     ///< front runs per direction (per round on the slab)
};

struct CvCalibrationResult {
  double d0 = 0;             ///< calibrated d0 (mm^2 per model unit)
  double r = 0;              ///< calibrated ratio
  double cv_along = 0, cv_across = 0;  ///< velocities measured with them (mm/ms)
  double d0_analytic = 0;    ///< d0 of the continuous bistable front for the target
  int iterations = 0;        ///< front runs (both directions, all rounds)
  CalibrationMesh mesh = CalibrationMesh::kuhn_cable;
  long mesh_tets = 0;        ///< tets of the slabs or the cable
  double mesh_mean_edge_mm = 0;  ///< their mean edge (mm; the mean over the slabs)
  double wall_ms = 0;        ///< time of the whole calibration (meshing included)
};

/// Throws InputError (field "target_cv" or "target_cv_across") if the target cannot be reached
/// (the front blocked or too slow at every diffusivity tried, up to r = 1 across).
CvCalibrationResult calibrate_conduction(const CvCalibrationParams& params);

}  // namespace proheart
