#pragma once
// The anatomy stage of the pipeline in one call: surface tags, LV axes, AHA segments, atlas
// zones and fibres (rule-based, or from an atlas / DTI vector image) for a myocardium tet mesh,
// with a JSON summary for the model's metadata.

#include <nlohmann/json.hpp>

#include <string>

#include "anatomy/aha.h"
#include "anatomy/atlas.h"
#include "anatomy/fibres.h"
#include "anatomy/lv_axes.h"
#include "anatomy/surface_tags.h"
#include "image/shape_interpolation.h"

namespace proheart {

struct AnatomyParams {
  SurfaceTagParams tags;             ///< tagging from a label image
  GeometryTagParams geometry_tags;   ///< tagging without one
  AxisMethod axis_method = AxisMethod::inertia;
  AhaParams aha;
  bool fibres = true;                ///< compute fibres (LDRB unless atlas vectors are given)
  LdrbParams ldrb;
};

/// An atlas for the anatomy stage: zones, fibre vectors, or both, on grids in one world frame.
struct AtlasInput {
  const Labels3* zones = nullptr;         ///< zone image (label per voxel, 0 = outside)
  std::string zones_source = "atlas";     ///< its file, for messages
  const VectorImage3* vectors = nullptr;  ///< fibre vectors (world components)
  std::string vectors_source = "vectors";
  AlignParams align;                      ///< aligns the zones' myocardium (else the vectors' support)
  const AffineMap* mesh_to_atlas = nullptr;  ///< a known mesh -> atlas map: used instead of aligning
  AtlasLabelParams label;
  VectorFibreParams vector_fibres;

  bool empty() const { return !zones && !vectors; }
};

/// The tools' --align: "auto" takes the mesh -> atlas map an earlier atlas step stored in a
/// model's metadata (/anatomy/atlas/alignment/mesh_to_atlas: `stored` receives it and
/// atlas.mesh_to_atlas points at it) when it applies — fibre vectors alone (they are in the
/// frame of the atlas aligned before), or the same zone image (/anatomy/atlas/zones_file) —
/// and otherwise aligns by rigid+scale; set atlas.zones and zones_source before the call.
/// "rigid+scale", "affine" and "none" set atlas.align.method. `source`: the model's file, for
/// messages. Returns how the atlas is aligned, for the tools' lines ("stored atlas alignment",
/// "rigid+scale alignment").
std::string choose_atlas_alignment(const std::string& align, const nlohmann::json& metadata,
                                   const std::string& source, AtlasInput& atlas, AffineMap& stored);

/// For a model meshed from an interpolated short-axis stack (report.base_slice >= 0): the base is
/// the basal slice's face, where the cavity is open, and the long axis runs from the base's
/// centre to the apex (a round, dilated LV has no clear principal axis). Sets the base plane and
/// the axis method of `p`; returns whether it did.
bool use_short_axis_base(const ShapeInterpolationReport& report, AnatomyParams& p);

struct Anatomy {
  SurfaceMap surfaces;     ///< lv_endo, rv_endo, epi, base (those present)
  LvAxes axes;
  std::vector<int> aha;    ///< per tet, 1..17 or 0 (RV free wall)
  FibreField fibres;       ///< empty matrices when params.fibres is false
  std::vector<int> zones;  ///< per tet atlas zone (0 = none); empty without atlas zones
  AtlasAlignment alignment;  ///< mesh -> atlas map (identity without an atlas)
  nlohmann::json summary;  ///< what was done: surfaces and their triangle counts, axes, AHA volumes, fibre method
};

/// Tags the surfaces (from `labels` when not null, else from geometry), computes the LV axes,
/// the AHA segments and (optionally) the fibres of `mesh`. With an atlas: aligns it
/// (atlas_alignment.h), labels the tets with its zones (atlas.h) and, when it has vectors,
/// maps the fibres from them instead of LDRB (the sheets are then LDRB's sheet direction made
/// orthogonal to the mapped fibre).
Anatomy build_anatomy(const TetMesh& mesh, const Labels3* labels, const AnatomyParams& params = {},
                      const AtlasInput& atlas = {});

/// The atlas part alone: alignment (or atlas.mesh_to_atlas), zones and vector fibres (those the
/// atlas has; sheets when `anatomy.surfaces` has lv_endo and epi), with the summary under
/// "atlas" and (for vectors) "fibres" in `anatomy.summary`. `sheets`: the LDRB parameters of the
/// sheet directions.
void apply_atlas(const TetMesh& mesh, const AtlasInput& atlas, Anatomy& anatomy, const LdrbParams& sheets = {});

/// JSON of the axes (mm, unit vectors), for metadata and reports.
nlohmann::json to_json(const LvAxes& axes);

}  // namespace proheart
