#pragma once
// Measures and topology checks of triangle surfaces.

#include <string>

#include "surface/tri_mesh.h"

namespace proheart {

/// Total area (mm^2): sum of |(v1-v0) x (v2-v0)| / 2 over the faces.
double surface_area(const TriMesh& mesh);

/// Signed enclosed volume (mm^3): sum of v0 . (v1 x v2) / 6 over the faces. Positive for a closed
/// surface with outward (counter-clockwise seen from outside) faces; meaningful only when closed.
double signed_volume(const TriMesh& mesh);

/// Combinatorial topology of a triangle surface (vertex positions are not used).
struct TopologyReport {
  bool closed = false;    ///< every edge has exactly two faces (no boundary, no >2 fan)
  bool manifold = false;  ///< edge-manifold (no edge with > 2 faces) and vertex-manifold (each
                          ///< vertex's faces form one fan), and no face repeats a vertex
  bool oriented = false;  ///< every edge shared by two faces is used in opposite directions
  int components = 0;     ///< connected components of the faces (through shared vertices)
  int euler = 0;          ///< V - E + F, counting only vertices used by faces
  int genus = -1;         ///< sum over components of (2 - chi_i) / 2 when closed, manifold and
                          ///< oriented; -1 otherwise
  long boundary_edges = 0;        ///< edges with one face
  long nonmanifold_edges = 0;     ///< edges with more than two faces
  long nonmanifold_vertices = 0;  ///< vertices whose faces form more than one fan
  long misoriented_edges = 0;     ///< two-face edges used twice in the same direction
  long degenerate_faces = 0;      ///< faces repeating a vertex index
  long unreferenced_vertices = 0; ///< vertices used by no face
  long vertices = 0, edges = 0, faces = 0;  ///< counts behind `euler`

  /// True when closed, manifold and oriented: a valid boundary for a volume mesher.
  bool watertight() const { return closed && manifold && oriented; }
  /// One line describing the report, for logs and error messages.
  std::string summary() const;
};

/// Checks the topology of `mesh`. Face indices must be in [0, #V) (InputError otherwise).
TopologyReport check_topology(const TriMesh& mesh);

}  // namespace proheart
