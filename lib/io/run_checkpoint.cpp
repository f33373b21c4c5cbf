#include "io/run_checkpoint.h"

#include <algorithm>
#include <cstdio>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hdf5.h"
#include "core/log.h"

namespace proheart {
namespace fs = std::filesystem;

namespace {

std::string part_name(std::size_t first) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "part_%09zu.h5", first);
  return buf;
}

// The first step of a committed part's name, or -1.
long part_first(const std::string& name) {
  unsigned long long first = 0;
  char tail[8] = {};
  if (name.size() != 17 || std::sscanf(name.c_str(), "part_%9llu.%2s", &first, tail) != 2 || std::string(tail) != "h5")
    return -1;
  return static_cast<long>(first);
}

double resolve_interval(const CheckpointOptions& o, const nlohmann::json& info) {
  if (o.interval_ms > 0) return o.interval_ms;
  return info.value("interval_ms", 0.0);
}

}  // namespace

// ---- SeriesParts -------------------------------------------------------------------------

SeriesParts::SeriesParts(fs::path dir, const TetMesh& mesh) : dir_(std::move(dir)), mesh_(mesh) {}
SeriesParts::~SeriesParts() = default;  // an open part is removed (TimeSeriesWriter without close)

void SeriesParts::clear() {
  part_.reset();
  std::error_code ec;
  fs::remove_all(dir_, ec);
  committed_ = open_steps_ = 0;
}

void SeriesParts::keep(std::size_t steps) {
  part_.reset();
  open_steps_ = 0;
  std::error_code ec;
  if (!fs::is_directory(dir_, ec)) {
    PROHEART_REQUIRE(steps == 0, dir_.string(), "", "missing: the checkpoint counts " << steps << " saved steps in it");
    committed_ = 0;
    return;
  }
  remove_stale_temporaries(dir_);
  std::vector<std::pair<long, fs::path>> parts;
  for (const auto& e : fs::directory_iterator(dir_)) {
    const long first = part_first(e.path().filename().string());
    if (first < 0) continue;
    fs::path xdmf = e.path();
    xdmf.replace_extension(".xdmf");
    if (static_cast<std::size_t>(first) >= steps) {  // made after the checkpoint: dropped
      fs::remove(e.path(), ec);
      fs::remove(xdmf, ec);
      PROHEART_INFO("checkpoint: dropped " << e.path().string() << " (steps after the checkpoint)");
    } else {
      parts.emplace_back(first, e.path());
    }
  }
  std::sort(parts.begin(), parts.end());
  std::size_t next = 0;
  for (const auto& [first, path] : parts) {
    PROHEART_REQUIRE(static_cast<std::size_t>(first) == next, dir_.string(), path.filename().string(),
                     "the saved steps have a gap: expected a part starting at step " << next);
    next += TimeSeriesReader(path).times_ms().size();
  }
  PROHEART_REQUIRE(next == steps, dir_.string(), "", "holds " << next << " saved steps, the checkpoint counts " << steps);
  committed_ = steps;
}

void SeriesParts::append(const TimeStep& step) {
  if (!part_) {
    create_output_folder(dir_);
    part_ = std::make_unique<TimeSeriesWriter>(dir_ / part_name(committed_), mesh_);
  }
  part_->append(step);
  ++open_steps_;
}

std::size_t SeriesParts::commit() {
  if (part_) {
    part_->close();
    part_.reset();
    committed_ += open_steps_;
    open_steps_ = 0;
  }
  return committed_;
}

void SeriesParts::copy_into(TimeSeriesWriter& w) {
  commit();
  std::vector<std::pair<long, fs::path>> parts;
  std::error_code ec;
  if (fs::is_directory(dir_, ec))
    for (const auto& e : fs::directory_iterator(dir_)) {
      const long first = part_first(e.path().filename().string());
      if (first >= 0) parts.emplace_back(first, e.path());
    }
  std::sort(parts.begin(), parts.end());
  for (const auto& [first, path] : parts) {
    PROHEART_REQUIRE(static_cast<std::size_t>(first) == w.step_count(), dir_.string(), path.filename().string(),
                     "the saved steps have a gap: expected a part starting at step " << w.step_count());
    const TimeSeriesReader r(path);
    for (std::size_t k = 0; k < r.times_ms().size(); ++k) w.append(r.step(k));
  }
}

void SeriesParts::remove() { clear(); }

// ---- simulate-heart ----------------------------------------------------------------------

nlohmann::json simulation_inputs(const fs::path& model_path, const nlohmann::json& scene) {
  return {{"model_content", file_fingerprint(model_path)}, {"scene", scene}};
}

SimulationCheckpoint::SimulationCheckpoint(const fs::path& out_dir, const nlohmann::json& inputs,
                                           const CheckpointOptions& opts, const TetMesh& mesh)
    : file_(out_dir / "checkpoint.h5", "simulate-heart", inputs),
      interval_ms_(opts.interval_ms),
      series_(std::make_unique<SeriesParts>(out_dir / "checkpoint.series", mesh)) {
  PROHEART_REQUIRE(std::isfinite(opts.interval_ms) && opts.interval_ms >= 0, "", "--checkpoint-interval-ms",
                   "must be >= 0 ms, got " << opts.interval_ms);
  const Eigen::Index n = mesh.point_count(), m = mesh.tet_count();
  if (opts.resume || enabled()) create_output_folder(out_dir);
  if (opts.resume) {
    std::size_t series_steps = 0;
    const nlohmann::json info = file_.read([&](const h5::File& f) {
      ep_loaded_.reset();
      mech_loaded_.reset();
      if (f.is_group("/ep")) ep_loaded_ = read_ep_state(f, "/ep", n);
      if (f.is_group("/mechanics")) mech_loaded_ = read_mechanics_state(f, "/mechanics", n, m);
      series_steps = static_cast<std::size_t>(std::max<std::int64_t>(0, f.read_int_attribute("/", "series_steps")));
    });
    interval_ms_ = resolve_interval(opts, info);
    series_->keep(series_steps);
    resumed_ = true;
    if (ep_loaded_ && ep_loaded_->finished) ep_done_ = ep_loaded_;
    PROHEART_INFO("resuming from " << file_.path().string() << " (t = " << info.value("time_ms", 0.0) << " ms, "
                                   << series_steps << " series steps kept)");
  } else if (enabled()) {
    file_.remove();
    series_->clear();
  }
}

void SimulationCheckpoint::write(const MechanicsState* mech, double time_ms) {
  const std::size_t steps = series_->commit();  // the steps first: the checkpoint then counts them
  file_.write(
      [&](h5::File& f) {
        f.write_attribute("/", "series_steps", static_cast<std::int64_t>(steps));
        if (ep_done_) write_ep_state(f, "/ep", *ep_done_);
        if (mech) write_mechanics_state(f, "/mechanics", *mech);
      },
      {{"time_ms", time_ms}, {"interval_ms", interval_ms_}, {"series_steps", steps}});
}

Checkpointing<EpState> SimulationCheckpoint::ep() {
  Checkpointing<EpState> c;
  c.resume = ep_loaded_ ? &*ep_loaded_ : nullptr;
  if (!enabled()) return c;
  c.interval_ms = interval_ms_;
  c.save = [this](const EpState& s) {
    // A finished EP state is kept: the mechanics' checkpoints carry it.
    if (s.finished) {
      ep_done_ = s;
      write(nullptr, s.time_ms);
      return;
    }
    file_.write([&](h5::File& f) {
      f.write_attribute("/", "series_steps", std::int64_t{0});
      write_ep_state(f, "/ep", s);
    }, {{"time_ms", s.time_ms}, {"interval_ms", interval_ms_}, {"ep_step", s.step}});
  };
  return c;
}

Checkpointing<MechanicsState> SimulationCheckpoint::mechanics() {
  Checkpointing<MechanicsState> c;
  c.resume = mech_loaded_ ? &*mech_loaded_ : nullptr;
  if (!enabled()) return c;
  c.interval_ms = interval_ms_;
  c.save = [this](const MechanicsState& s) { write(&s, s.beat ? s.beat->stepper.t_ms : 0.0); };
  return c;
}

void SimulationCheckpoint::finish() {
  if (!enabled() && !resumed_) return;
  file_.remove();
  series_->remove();
}

// ---- segment-sequence --------------------------------------------------------------------

nlohmann::json segmentation_inputs(const fs::path& model_path, const std::vector<Image3<float>>& frames,
                                   const std::vector<double>& times_ms, const std::string& model_kind,
                                   const nlohmann::json& params) {
  Fingerprint fp;
  fp.add(times_ms);
  for (const auto& f : frames) {
    fp.add(f.geometry().dims);
    fp.add(f.geometry().affine);
    fp.add(f.data(), f.size() * sizeof(float));
  }
  return {{"model_content", file_fingerprint(model_path)}, {"sequence_content", fp.hex()}, {"model", model_kind},
          {"params", params}};
}

SegmentationCheckpoint::SegmentationCheckpoint(const fs::path& out_dir, const nlohmann::json& inputs,
                                               const CheckpointOptions& opts, const TetMesh& mesh)
    : file_(out_dir / "checkpoint.h5", "segment-sequence", inputs), interval_ms_(opts.interval_ms) {
  PROHEART_REQUIRE(std::isfinite(opts.interval_ms) && opts.interval_ms >= 0, "", "--checkpoint-interval-ms",
                   "must be >= 0 ms, got " << opts.interval_ms);
  if (opts.resume || enabled()) create_output_folder(out_dir);
  if (opts.resume) {
    const nlohmann::json info = file_.read([&](const h5::File& f) {
      loaded_ = read_segmentation_state(f, "/segmentation", mesh.point_count(), mesh.tet_count());
    });
    interval_ms_ = resolve_interval(opts, info);
    PROHEART_INFO("resuming from " << file_.path().string() << " (t = " << info.value("time_ms", 0.0) << " ms)");
  } else if (enabled()) {
    file_.remove();
  }
}

Checkpointing<SegmentationState> SegmentationCheckpoint::segmentation() {
  Checkpointing<SegmentationState> c;
  c.resume = loaded_ ? &*loaded_ : nullptr;
  if (!enabled()) return c;
  c.interval_ms = interval_ms_;
  c.save = [this](const SegmentationState& s) {
    file_.write([&](h5::File& f) { write_segmentation_state(f, "/segmentation", s); },
                {{"time_ms", s.stepper.t_ms}, {"interval_ms", interval_ms_}, {"frame", s.frame}});
  };
  return c;
}

void SegmentationCheckpoint::finish() {
  if (enabled() || loaded_) file_.remove();
}

}  // namespace proheart
