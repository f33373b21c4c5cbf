#pragma once
// The anatomy stage of the pipeline in one call: surface tags, LV axes, AHA segments and
// rule-based fibres for a myocardium tet mesh, with a JSON summary for the model's metadata.

#include <nlohmann/json.hpp>

#include "anatomy/aha.h"
#include "anatomy/fibres.h"
#include "anatomy/lv_axes.h"
#include "anatomy/surface_tags.h"

namespace proheart {

struct AnatomyParams {
  SurfaceTagParams tags;             ///< tagging from a label image
  GeometryTagParams geometry_tags;   ///< tagging without one
  AxisMethod axis_method = AxisMethod::inertia;
  AhaParams aha;
  bool fibres = true;                ///< compute LDRB fibres
  LdrbParams ldrb;
};

struct Anatomy {
  SurfaceMap surfaces;     ///< lv_endo, rv_endo, epi, base (those present)
  LvAxes axes;
  std::vector<int> aha;    ///< per tet, 1..17 or 0 (RV free wall)
  FibreField fibres;       ///< empty matrices when params.fibres is false
  nlohmann::json summary;  ///< what was done: surfaces and their triangle counts, axes, AHA volumes, fibre method
};

/// Tags the surfaces (from `labels` when not null, else from geometry), computes the LV axes,
/// the AHA segments and (optionally) the fibres of `mesh`.
Anatomy build_anatomy(const TetMesh& mesh, const Labels3* labels, const AnatomyParams& params = {});

/// JSON of the axes (mm, unit vectors), for metadata and reports.
nlohmann::json to_json(const LvAxes& axes);

}  // namespace proheart
