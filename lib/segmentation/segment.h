#pragma once
// The deformable-model segmentation of a 4D image sequence (Sermesant's thesis, section 6): a
// volumetric heart model placed at end-diastole (frame 0) is moved through the sequence by the
// mechanics' integrator (mechanics/dynamics.h) under
//   passive      image forces + elasticity and damping only;
//   proactive    image forces + the electromechanical model: the seed's contraction law driven
//                by an eikonal activation (ep/eikonal.h), timed so that systole falls in the
//                sequence's cycle; no pressure and no isovolumetric phase: the image forces are
//                the only boundary conditions (seed 6.2);
//   model-only   the electromechanical model without image forces (the seed's dashed line).
//
// Timing of the proactive contraction: the activation starts at frame 0 (ED, the QRS) and each
// node stays depolarised for APD = t_ES - t_0 - (first activation time), so that the first
// tissue to contract starts relaxing at end-systole and the contraction holds until then; t_ES
// is given or estimated from the images as the frame that differs most from frame 0 inside the
// model's bounding box (the largest deformation of the cycle).
//
// The time step divides the frame interval (dt = interval / ceil(interval / dt_max)), so every
// frame time is a step; the image force at a step is the interpolation of the forces on the two
// frames around it (segmentation/image_forces.h). The result is the displacement of every node at
// every frame time, and the LV/RV cavity volumes (lib/analysis, endocardium closed at the base).
//
// Units: mm, ms, kPa, mL for volumes.

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/checkpoint.h"
#include "image/image3.h"
#include "mechanics/contraction.h"
#include "mechanics/dynamics.h"
#include "segmentation/image_forces.h"

namespace proheart {

enum class SegmentationModel { passive, proactive, model_only };
/// "passive", "proactive", "model-only"; parse_segmentation_model is its inverse (InputError
/// naming `source` and field "model").
std::string segmentation_model_name(SegmentationModel m);
SegmentationModel parse_segmentation_model(const std::string& name, const std::string& source = "");

struct SegmentationParams {
  SegmentationModel model = SegmentationModel::proactive;
  ImageForceParams forces;
  /// Material, damping, integrator; dt_ms is the largest step (ms). Defaults: the heart's
  /// (mechanics/scene.h: corotational, length dependence), 1e-3 of the tets may invert briefly.
  DynamicsParams dynamics = segmentation_dynamics_defaults();
  /// The contraction law; sigma0 60 kPa (see segmentation_contraction_defaults).
  ContractionParams contraction = segmentation_contraction_defaults();
  double cv_mm_per_ms = 0.6;                ///< eikonal conduction velocity along the fibres (mm/ms)
  std::optional<double> es_time_ms;         ///< end-systole; empty = estimated from the images
  std::optional<double> apd_ms;             ///< action potential duration; empty = from t_ES
  bool progress = false;                    ///< a progress line on stderr

  static DynamicsParams segmentation_dynamics_defaults();
  static ContractionParams segmentation_contraction_defaults();
};

/// Reads the segment-sequence parameter file: the image-force keys (image_forces.h) plus
/// "dt_ms", "sigma0_kPa", "cv_mm_per_ms", "es_time_ms", "apd_ms", "corotational",
/// "E_along_kPa", "E_across_kPa", "rayleigh_alpha_per_ms", "rayleigh_beta_ms". InputError naming
/// `source` and the key for an unknown key or an impossible value.
void segmentation_params_from_json(const nlohmann::json& j, SegmentationParams& p, const std::string& source);

/// What the segmentation needs of the heart model (plain data: lib/segmentation cannot see lib/io).
struct SegmentationModelInput {
  const TetMesh* mesh = nullptr;
  std::map<std::string, Triangles> surfaces;  ///< lv_endo (required), rv_endo, epi, base
  Points fibres;                              ///< #M unit fibres (required by proactive, model-only)
  std::vector<int> labels;                    ///< per-tet zones (optional)
  std::string source = "model";               ///< for messages
};

/// One segmented frame.
struct SegmentedFrame {
  double time_ms = 0;
  Points displacement;      ///< #N by 3 (mm) from the model's rest (ED) positions
  double lv_volume_ml = 0;
  double rv_volume_ml = 0;  ///< 0 without rv_endo
  double mean_sigma_kPa = 0;     ///< volume-weighted active stress
  double force_confidence = 0;   ///< mean image-force confidence at the frame (0: no image force)
  double wall_ms = 0;            ///< time spent since the previous frame
};

struct SegmentationResult {
  std::vector<SegmentedFrame> frames;
  double dt_ms = 0;
  long steps = 0;
  double es_time_ms = 0;            ///< used by the contraction (given or estimated)
  double apd_ms = 0;
  double mean_activation_ms = 0;
  double wall_ms = 0;
  nlohmann::json summary;           ///< model, parameters, intensities, timing (units in the keys)
};

/// A segmentation at the end of a frame (a checkpoint): the integrator's history, sigma_c, the
/// image forces' state, the frames made so far and the step count.
struct SegmentationState {
  std::size_t frame = 0;          ///< frames done (the next is frame + 1 ... as in times_ms)
  long steps = 0;
  DynamicsState stepper;
  std::vector<double> sigma_kPa;  ///< #M, empty without contraction
  ImageForceState forces;         ///< unused for model-only
  std::vector<SegmentedFrame> frames;
};
void write_segmentation_state(h5::File& f, const std::string& group, const SegmentationState& s);
SegmentationState read_segmentation_state(const h5::File& f, const std::string& group, Eigen::Index nodes,
                                          Eigen::Index tets);

/// The frame that differs most from frame 0 (mean |I_f - I_0| over the voxels of the box
/// `lo`..`hi`, world mm), its time in ms; times_ms[0] for a single frame.
double estimate_es_time(const std::vector<Image3<float>>& frames, const std::vector<double>& times_ms, const Vec3& lo,
                        const Vec3& hi);

/// Segments the sequence (frames and times as in Sequence4). `frame` (if set) receives each
/// frame as it is made; `checkpointing` saves the state at the end of a frame every interval of
/// sequence time and resumes from one (a resumed run calls `frame` for the new frames only).
/// InputError for a bad model (no lv_endo, no fibres where needed), a
/// sequence of one frame, frames of different grids, NaN voxels, a model outside the image;
/// NumericalError if the integration blows up.
SegmentationResult segment_sequence(const SegmentationModelInput& model, const std::vector<Image3<float>>& frames,
                                    const std::vector<double>& times_ms, const SegmentationParams& params,
                                    const std::string& sequence_source = "sequence",
                                    const std::function<void(const SegmentedFrame&)>& frame = {},
                                    const Checkpointing<SegmentationState>& checkpointing = {});

}  // namespace proheart
