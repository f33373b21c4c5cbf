#pragma once
// Per-frame geometric comparison of a moving heart model with the phantom's exact truth: at each
// frame time t of the model's motion (from a segmentation, a simulation or make-phantom's exact
// motion), the model's surfaces moved by that frame's displacement against the phantom's exact
// surfaces at t (phantom_surfaces.h, rebuilt from truth.json's parameters):
//   - per surface of the model that the phantom has (lv_endo, rv_endo, epi): mean, 95th
//     percentile and Hausdorff distance (mm), symmetric (analysis/surface_distance.h);
//   - the LV cavity closed by its base (analysis/cavity_volume.h, the fan cap over the
//     endocardium's base loop) against the phantom's true LV cavity (the exact endocardium closed
//     by its base-plane disc): Dice on a common grid of columns (analysis/cavity_overlap.h);
//   - the LV volume of the model (the closed cavity's, as heart-report measures it) against the
//     phantom's analytic volume (1 - EF f(t)) V(0), error in mL and %.
// The cycle's figures (EF error, peak twist error) are lib/io/report.h's compare_with_phantom_truth.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/cavity_overlap.h"
#include "analysis/motion_analysis.h"
#include "analysis/surface_distance.h"
#include "phantom/phantom.h"

namespace proheart {

/// Defaults chosen by measured speed against error: on the ES frame of a coarse segmentation of
/// the phantom cine (5,754 tets), against a converged reference (edge 0.5, spacing 0.5, grid
/// 0.25 mm), these defaults change the mean and 95th-percentile distances by < 0.02 mm, the
/// Hausdorff distance by < 0.005 mm and the Dice by < 0.0003, at 0.3-0.7 s per frame against
/// 3.8-19 s for the reference and 0.7-2.1 s for 1 mm.
struct PhantomComparisonParams {
  /// Edge (mm) of the exact surfaces' meshes: every vertex lies on the analytic surface, the
  /// chords deviate from it by about edge^2 / (8 radius) (0.02 mm at 1.5 mm on the LV apex,
  /// radius of curvature a^2 / c = 14 mm; 0.01 mm on its 28 mm equator).
  double truth_edge_mm = 1.5;
  /// Spacing (mm) of the sample points on both surfaces (surface_distance_stats).
  double sample_spacing_mm = 1.5;
  /// Column spacing (mm) of the Dice grid (closed_surface_overlap), world x and y.
  double dice_grid_mm = 0.5;
};

/// One surface at one frame.
struct SurfaceFrameError {
  std::string surface;         ///< lv_endo, rv_endo or epi
  SurfaceDistanceStats d;      ///< a = the model's surface, b = the true surface
};

struct PhantomFrameError {
  int frame = 0;
  double time_ms = 0;
  std::vector<SurfaceFrameError> surfaces;  ///< in PhantomFrameComparison::surfaces' order
  VolumeOverlap lv_overlap;                 ///< a = model's closed LV cavity, b = the true one
  double lv_dice = 0;
  double lv_volume_model_ml = 0;            ///< closed cavity of the model (divergence theorem)
  double lv_volume_truth_ml = 0;            ///< analytic
  double lv_volume_error_ml = 0;            ///< model - truth
  double lv_volume_error_percent = 0;       ///< 100 (model - truth) / truth
  const SurfaceFrameError* find(const std::string& surface) const;
};

struct PhantomFrameComparison {
  PhantomComparisonParams params;
  std::vector<std::string> surfaces;  ///< compared, in the order lv_endo, rv_endo, epi
  std::vector<std::string> skipped;   ///< surfaces of the model the phantom lacks (rv_endo of an LV-only one)
  std::vector<PhantomFrameError> frames;
  int ed_frame = 0;  ///< the truth's ED among the frames: largest true LV volume
  int es_frame = 0;  ///< the truth's ES among the frames: smallest true LV volume
};

/// The phantom of a truth JSON (make-phantom's truth.json) from its "parameters". InputError
/// naming `truth_file` and the field if "parameters" is missing or invalid, or if the rebuilt
/// phantom disagrees with the truth's own "summary" (lv_edv_ml, lv_ef, period_ms), which would
/// mean the parameters are not those that made the truth.
Phantom phantom_from_truth(const nlohmann::json& truth, const std::string& truth_file);

/// The per-frame comparison of `motion` (its reference mesh, surfaces, frame times and
/// displacements) with the phantom `ph`. InputError (motion.series_file, field "times_ms") if a
/// frame time lies outside the phantom's cycle [0, period_ms]; (motion.model_file,
/// "surfaces/lv_endo") without an LV endocardium, or one that is not a surface with a base loop;
/// (field of `params`) for non-positive spacings.
PhantomFrameComparison compare_with_phantom_frames(const HeartMotion& motion, const Phantom& ph,
                                                   const PhantomComparisonParams& params = {});

/// Everything, with units: {"params", "surfaces", "ed_frame", "es_frame", "frames": [{frame,
/// time_ms, <surface>: {mean_mm, p95_mm, hausdorff_mm, directed...}, lv_dice, lv_volume_*}],
/// "ed"/"es": the rows of those frames}.
nlohmann::json to_json(const PhantomFrameComparison& c);

}  // namespace proheart
