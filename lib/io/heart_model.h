#pragma once
// HeartModel: the volumetric heart model every tool reads or writes (.h5 with an .xdmf beside it).
// Plain data: the stages (meshing, anatomy, fibres) fill its parts; lib/io reads and writes it.

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/types.h"
#include "tetmesh/tet_mesh.h"

namespace proheart {

struct HeartModel {
  TetMesh mesh;                 ///< points (mm) and positively oriented tets
  std::vector<int> labels;      ///< per tet: anatomical (atlas) zone, 0 = none; empty if not labelled
  std::vector<int> aha;         ///< per tet: AHA segment 1..17, 0 = none (RV, base); empty if absent
  Points fibres;                ///< per tet: unit fibre direction (#M by 3); empty if absent
  Points sheets;                ///< per tet: unit sheet direction (#M by 3), optional
  /// Named boundary surfaces ("lv_endo", "rv_endo", "epi", "base"): triangles indexing
  /// mesh.points, oriented outward from the myocardium.
  std::map<std::string, Triangles> surfaces;
  /// Units, source image, the parameters that made it, the proheart version, ...
  nlohmann::json metadata = nlohmann::json::object();
};

}  // namespace proheart
