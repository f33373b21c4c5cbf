#pragma once
// A model's contour on an image slice, and its distance to an expert's contour on that slice.
//
// Short-axis cine slices are planes in world space (a slice's pixel centres); an expert traces
// the LV endocardium on each as a closed polygon. The model's contour on the same slice is the
// section of its (moved) surface by the slice's plane: the segments where the plane cuts its
// triangles. Both lie in the plane, so their distance is a 2D one: from each expert vertex to the
// nearest model segment, and from points along the model's segments (every <= 0.5 mm) to the
// nearest edge of the expert polygon. The mean of the two directed means is the symmetric mean
// contour distance (the "average perpendicular distance" of the Sunnybrook evaluation, made
// symmetric); the largest of all is the contour's Hausdorff distance.

#include <utility>
#include <vector>

#include "core/types.h"

namespace proheart {

/// The section of a triangle surface by a plane: unordered segments (world mm).
struct PlaneSection {
  std::vector<std::pair<Vec3, Vec3>> segments;
  double length_mm = 0;
  bool empty() const { return segments.empty(); }
};

/// Cuts the triangles T of the surface with vertices X (#N x 3, mm) by the plane through
/// `point` with unit normal `normal`. A vertex exactly on the plane counts as above it, so a
/// plane through a vertex or an edge gives each crossing once.
PlaneSection section_by_plane(const Points& X, const Triangles& T, const Vec3& point, const Vec3& normal);

struct ContourDistance {
  bool model_present = false;       ///< the model's surface crosses the slice
  double model_to_expert_mm = 0;    ///< mean over points along the model's section
  double expert_to_model_mm = 0;    ///< mean over the expert polygon's vertices
  double mean_mm = 0;               ///< (model_to_expert + expert_to_model) / 2
  double hausdorff_mm = 0;          ///< largest of both directions
  double model_length_mm = 0, expert_length_mm = 0;
};

/// Distance between a model's section and an expert's closed polygon (world mm, >= 3 vertices,
/// in the section's plane). An empty section gives model_present = false and zeros.
ContourDistance contour_distance(const PlaneSection& model, const std::vector<Vec3>& expert_polygon);

}  // namespace proheart
