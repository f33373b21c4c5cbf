#pragma once
// The checkpoints of simulate-heart and segment-sequence in their output folder
// (core/checkpoint.h says what a checkpoint is):
//
//   OUT/checkpoint.h5       the steppers' states, written atomically every interval of simulated
//                           time: /ep (Aliev-Panfilov, ep/monodomain.h EpState), /mechanics
//                           (the calibrated sigma0 and the beat, mechanics/scene.h MechanicsState),
//                           /segmentation (segmentation/segment.h SegmentationState)
//   OUT/checkpoint.series/  a heartbeat's series as it is streamed: the steps saved so far, in
//                           parts (each a small series file, part_<first step>.h5) closed and
//                           renamed into place just before each checkpoint is written. A resume
//                           keeps the parts the checkpoint counts, removes any later one (steps
//                           made after the checkpoint) and appends after them; the final
//                           OUT/beat.h5 is written from the parts at the end, so it holds the
//                           same steps, bit for bit, as an uninterrupted run's.
//
// The Aliev-Panfilov frames and the segmented frames are kept in memory by their runs until the
// series is written at the end (as without checkpoints), so they are part of the state. Both
// files are removed once the run's outputs are complete. An eikonal activation is not
// checkpointed: it is recomputed on resume (a second at most).
//
// --resume with no checkpoint in OUT is an InputError (exit 2), not a silent start from
// scratch: a mistyped output folder must not restart a long run. A checkpoint of other inputs
// (the model's content, the scene or parameters, the options that change the result) is an
// InputError naming OUT/checkpoint.h5 and the first input that differs.

#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "core/checkpoint.h"
#include "ep/monodomain.h"
#include "io/time_series.h"
#include "mechanics/scene.h"
#include "segmentation/segment.h"

namespace proheart {

/// A streamed series kept in parts that survive a kill (see the file comment).
class SeriesParts {
 public:
  SeriesParts(std::filesystem::path dir, const TetMesh& mesh);
  ~SeriesParts();
  SeriesParts(const SeriesParts&) = delete;
  SeriesParts& operator=(const SeriesParts&) = delete;
  const std::filesystem::path& dir() const { return dir_; }
  /// Removes every part (a fresh start).
  void clear();
  /// Keeps the parts that hold steps [0, steps), removes later ones and the temporaries of a
  /// killed run; InputError naming the folder if the parts kept do not hold exactly those steps.
  void keep(std::size_t steps);
  void append(const TimeStep& step);
  /// Closes the part being written and renames it into place: returns the steps committed.
  std::size_t commit();
  std::size_t committed() const { return committed_; }
  /// Commits the part being written, then appends every committed step, in order, to `w`.
  void copy_into(TimeSeriesWriter& w);
  /// Removes the folder.
  void remove();

 private:
  std::filesystem::path dir_;
  TetMesh mesh_;
  std::size_t committed_ = 0, open_steps_ = 0;
  std::unique_ptr<TimeSeriesWriter> part_;
};

/// Checkpointing options of a tool: the interval (simulated ms; 0: none) and --resume.
struct CheckpointOptions {
  double interval_ms = 0;
  bool resume = false;
};

/// simulate-heart's checkpoint (EP alone, or EP and mechanics).
class SimulationCheckpoint {
 public:
  /// `inputs`: what the run's result depends on (simulation_inputs). With opts.resume, reads
  /// OUT/checkpoint.h5 (InputError if there is none or it belongs to other inputs); its interval
  /// goes on unless opts.interval_ms gives another. Without it, clears a previous checkpoint.
  SimulationCheckpoint(const std::filesystem::path& out_dir, const nlohmann::json& inputs,
                       const CheckpointOptions& opts, const TetMesh& mesh);
  bool enabled() const { return interval_ms_ > 0; }
  bool resumed() const { return resumed_; }
  /// For MonodomainSolver::run and run_mechanics_scene (resume set from the file when resuming).
  Checkpointing<EpState> ep();
  Checkpointing<MechanicsState> mechanics();
  /// The beat's series: into the parts when enabled (a resume keeps those the checkpoint has).
  SeriesParts* series() { return enabled() ? series_.get() : nullptr; }
  /// The run's outputs are complete: removes the checkpoint and the parts.
  void finish();

 private:
  void write(const MechanicsState* mech, double time_ms);
  CheckpointFile file_;
  double interval_ms_ = 0;
  bool resumed_ = false;
  std::optional<EpState> ep_loaded_, ep_done_;
  std::optional<MechanicsState> mech_loaded_;
  std::unique_ptr<SeriesParts> series_;
};

/// The inputs of a simulate-heart run: the model file's content fingerprint and the scene.
nlohmann::json simulation_inputs(const std::filesystem::path& model_path, const nlohmann::json& scene);

/// segment-sequence's checkpoint.
class SegmentationCheckpoint {
 public:
  SegmentationCheckpoint(const std::filesystem::path& out_dir, const nlohmann::json& inputs,
                         const CheckpointOptions& opts, const TetMesh& mesh);
  bool enabled() const { return interval_ms_ > 0; }
  Checkpointing<SegmentationState> segmentation();
  void finish();

 private:
  CheckpointFile file_;
  double interval_ms_ = 0;
  std::optional<SegmentationState> loaded_;
};

/// The inputs of a segmentation: the model file's fingerprint, the sequence's (its voxels and
/// frame times as segmented, after --ed-frame or --frame-interval-ms), the model kind and the
/// parameters.
nlohmann::json segmentation_inputs(const std::filesystem::path& model_path, const std::vector<Image3<float>>& frames,
                                   const std::vector<double>& times_ms, const std::string& model_kind,
                                   const nlohmann::json& params);

}  // namespace proheart
