#pragma once
// A model's motion (a segmentation or a simulation series) against expert contours traced on the
// image slices: per contoured slice and phase, the distance between the model's contour (its
// surface cut by the slice's plane) and the expert's, and overlays of both on the image.
//
// The model's surface for an endocardial contour is "lv_endo", for an epicardial one "epi". A
// series frame is matched to an image phase by the series' metadata "source_frames" (the image
// frame index of each series frame, written by segment-sequence, with --ed-frame turning the
// cycle); without it, series frame k is image frame k.

#include <filesystem>
#include <string>
#include <vector>

#include "analysis/contour_distance.h"
#include "image/contours.h"
#include "io/heart_model.h"
#include "io/report.h"
#include "io/time_series.h"

namespace proheart {

struct SliceContourResult {
  ContourKind kind = ContourKind::endo;
  int slice = 0, phase = 0;  ///< image slice (k) and frame of the contour
  int series_frame = -1;     ///< the series frame at that phase (-1: none)
  std::filesystem::path file;
  ContourDistance distance;
};

struct PhaseContourSummary {
  ContourKind kind = ContourKind::endo;
  int phase = 0, series_frame = -1;
  int slices = 0, slices_with_model = 0;  ///< contoured slices; those the model's surface crosses
  double mean_mm = 0;                     ///< mean over the slices with a model contour
  double max_hausdorff_mm = 0;
};

struct ContourComparison {
  std::vector<SliceContourResult> slices;
  std::vector<PhaseContourSummary> phases;
};

/// The series frame of each image frame: inverse of the series' "source_frames" (-1 where none).
std::vector<int> series_frame_of_phase(const TimeSeries& series, int image_frames);

/// The model's position at series frame f: points + displacement (the reference when the series
/// has no displacement).
Points moved_points(const TimeSeries& series, int frame);

/// Every contour against the model's surface at its phase. `grid`: the image's geometry (slice k's
/// plane is the plane of the pixel centres of k; its normal the cross product of the in-plane
/// axes). InputError (field "surfaces/<name>") if the model lacks the surface a contour needs.
ContourComparison compare_with_contours(const HeartModel& model, const TimeSeries& series, const ImageGeometry& grid,
                                        int image_frames, const std::vector<ExpertContour>& contours);

/// The model's contour on slice k at series frame f, in pixel coordinates (column, row), as
/// consecutive segment end points (for an OverlayContour with segments = true).
std::vector<Eigen::Vector2d> model_contour_pixels(const Points& moved, const Triangles& surface, const ImageGeometry& grid,
                                                  int slice);

/// Writes DIR/contours_slice_KK.png for every contoured slice: the image at each contoured phase
/// side by side (ED, ES), the expert's contours and the model's on each. Returns the files.
std::vector<std::filesystem::path> write_contour_overlays(const HeartModel& model, const TimeSeries& series,
                                                          const Sequence4& images,
                                                          const std::vector<ExpertContour>& contours,
                                                          const std::filesystem::path& dir);

/// The comparison as JSON (per slice and per phase).
nlohmann::json to_json(const ContourComparison& c);

/// The model's LV cavity volume (mL) at each contoured phase beside the experts' (slice summation
/// of their contours on the 8-10 mm slices, contoured_phases), and the distances.
struct ExpertVolumeRow {
  int phase = 0, series_frame = -1;
  double expert_ml = 0, model_ml = 0;
};
std::vector<ExpertVolumeRow> expert_volume_rows(const std::vector<ContouredPhase>& phases,
                                                const std::vector<double>& model_lv_volume_mm3,
                                                const std::vector<int>& series_frame_of_phase);

/// The report page's section: the volumes, the per-phase and per-slice distances, the overlays
/// (file names relative to the page).
HtmlSection contour_report_section(const ContourComparison& c, const std::vector<ExpertVolumeRow>& volumes,
                                   const std::vector<std::filesystem::path>& overlays);

}  // namespace proheart
