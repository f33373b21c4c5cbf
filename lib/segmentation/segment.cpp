// The deformable-model segmentation of a 4D sequence: passive, pro-active and model-only
// (see segment.h for the method, the timing of the contraction and the units).

#include "segmentation/segment.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "analysis/cavity_volume.h"
#include "core/error.h"
#include "core/hdf5.h"
#include "core/log.h"
#include "ep/scene.h"
#include "mechanics/scene.h"

namespace proheart {

std::string segmentation_model_name(SegmentationModel m) {
  switch (m) {
    case SegmentationModel::passive: return "passive";
    case SegmentationModel::proactive: return "proactive";
    case SegmentationModel::model_only: return "model-only";
  }
  return "?";
}

SegmentationModel parse_segmentation_model(const std::string& name, const std::string& source) {
  if (name == "passive") return SegmentationModel::passive;
  if (name == "proactive" || name == "pro-active") return SegmentationModel::proactive;
  if (name == "model-only" || name == "model_only") return SegmentationModel::model_only;
  throw InputError(source, "model", "unknown segmentation model '" + name + "' (expected passive, proactive or model-only)");
}

DynamicsParams SegmentationParams::segmentation_dynamics_defaults() {
  DynamicsParams d = heart_dynamics_defaults();
  d.dt_ms = 2.0;
  // A coarse model's basal corners (the RV's thin rim between rv_endo and epi) are pulled by
  // image forces of two regions: a few slivers may invert for a few steps and recover.
  d.max_inverted_fraction = 1e-3;
  return d;
}

ContractionParams SegmentationParams::segmentation_contraction_defaults() {
  // With no cavity pressure to resist it, 60 kPa shortens a coarse phantom heart (LV wall
  // 10 mm) to an LV EF of about 60 %, a normal heart's: the prior the image forces correct.
  ContractionParams c;
  c.sigma0_kPa = 60.0;
  return c;
}

void segmentation_params_from_json(const nlohmann::json& j, SegmentationParams& p, const std::string& source) {
  PROHEART_REQUIRE(j.is_object(), source, "", "the segmentation parameters must be a JSON object");
  nlohmann::json forces = nlohmann::json::object();
  auto number = [&](const nlohmann::json& v, const std::string& key, double lo, bool lo_open) {
    PROHEART_REQUIRE(v.is_number(), source, key, "must be a number, got " << v.dump());
    const double x = v.get<double>();
    PROHEART_REQUIRE(std::isfinite(x) && (lo_open ? x > lo : x >= lo), source, key,
                     "must be " << (lo_open ? "> " : ">= ") << lo << ", got " << x);
    return x;
  };
  for (const auto& [key, v] : j.items()) {
    if (key == "dt_ms") p.dynamics.dt_ms = number(v, key, 0, true);
    else if (key == "sigma0_kPa") p.contraction.sigma0_kPa = number(v, key, 0, false);
    else if (key == "cv_mm_per_ms") p.cv_mm_per_ms = number(v, key, 0, true);
    else if (key == "es_time_ms") p.es_time_ms = number(v, key, 0, false);
    else if (key == "apd_ms") p.apd_ms = number(v, key, 0, true);
    else if (key == "E_along_kPa") p.dynamics.elasticity.material.E_along_kPa = number(v, key, 0, true);
    else if (key == "E_across_kPa") p.dynamics.elasticity.material.E_across_kPa = number(v, key, 0, true);
    else if (key == "rayleigh_alpha_per_ms") p.dynamics.rayleigh_alpha_per_ms = number(v, key, 0, false);
    else if (key == "rayleigh_beta_ms") p.dynamics.rayleigh_beta_ms = number(v, key, 0, false);
    else if (key == "corotational") {
      PROHEART_REQUIRE(v.is_boolean(), source, key, "must be true or false, got " << v.dump());
      p.dynamics.corotational = v.get<bool>();
    } else forces[key] = v;
  }
  image_force_params_from_json(forces, p.forces, source);
}

double estimate_es_time(const std::vector<Image3<float>>& frames, const std::vector<double>& times_ms, const Vec3& lo,
                        const Vec3& hi) {
  PROHEART_ASSERT(!frames.empty() && frames.size() == times_ms.size(), "estimate_es_time: frames and times differ");
  const ImageGeometry& g = frames[0].geometry();
  // The index box of the world box (its 8 corners), clamped to the grid.
  Vec3 ilo = Vec3::Constant(1e300), ihi = Vec3::Constant(-1e300);
  for (int c = 0; c < 8; ++c) {
    const Vec3 x((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(), (c & 4) ? hi.z() : lo.z());
    const Vec3 u = g.world_to_index(x);
    ilo = ilo.cwiseMin(u);
    ihi = ihi.cwiseMax(u);
  }
  Vec3i a, b;
  for (int d = 0; d < 3; ++d) {
    a[d] = std::clamp(static_cast<int>(std::floor(ilo[d])), 0, g.dims[d] - 1);
    b[d] = std::clamp(static_cast<int>(std::ceil(ihi[d])), 0, g.dims[d] - 1);
  }
  std::size_t best = 0;
  double best_diff = -1;
  for (std::size_t f = 1; f < frames.size(); ++f) {
    double s = 0;
    for (int k = a.z(); k <= b.z(); ++k)
      for (int j = a.y(); j <= b.y(); ++j)
        for (int i = a.x(); i <= b.x(); ++i) s += std::abs(frames[f](i, j, k) - frames[0](i, j, k));
    if (s > best_diff) {
      best_diff = s;
      best = f;
    }
  }
  return times_ms[best];
}

namespace {

// The electromechanical part: eikonal activation from the default Durrer-like sites, intervals
// of activation + APD, the contraction law.
struct ActiveModel {
  std::optional<Contraction> contraction;
  double mean_activation_ms = 0;
  double apd_ms = 0;
  std::string activation_source;
};

ActiveModel build_active_model(const SegmentationModelInput& m, const SegmentationParams& p, double t0,
                               double es_time) {
  ActiveModel a;
  const TetMesh& mesh = *m.mesh;
  PROHEART_REQUIRE(m.fibres.rows() == mesh.tet_count(), m.source, "fibres",
                   "the " << segmentation_model_name(p.model)
                          << " model contracts along the fibres: the model needs one fibre per tet (mesh-from-image "
                             "computes them), got "
                          << m.fibres.rows() << " for " << mesh.tet_count() << " tets");
  const nlohmann::json scene = {{"ep_model", "eikonal"}, {"cv_mm_per_ms", p.cv_mm_per_ms}};
  const EpScene ep = parse_ep_scene(scene, "segmentation");
  const EpSetup setup = build_ep_setup(ep, mesh, m.surfaces, m.labels, m.fibres, m.source);
  const EikonalResult R = eikonal_activation(mesh, setup.eikonal, m.source);
  std::vector<double> act = R.activation_ms;
  double sum = 0, first = 1e300;
  long n = 0;
  for (double& t : act)
    if (t >= 0) {
      sum += t;
      first = std::min(first, t);
      ++n;
      t += t0;
    }
  if (n == 0) first = 0;
  a.mean_activation_ms = n ? sum / static_cast<double>(n) : 0;
  a.apd_ms = p.apd_ms ? *p.apd_ms : std::max(50.0, es_time - t0 - first);
  const DepolarisationIntervals iv = intervals_from_activation(act, a.apd_ms);
  a.activation_source = iv.source;
  a.contraction.emplace(mesh, p.contraction, iv, "segmentation");
  return a;
}

struct Cavities {
  std::optional<CavityTopology> lv, rv;
};

Cavities cavities_of(const SegmentationModelInput& m) {
  Cavities c;
  PROHEART_REQUIRE(m.surfaces.count("lv_endo") && m.surfaces.at("lv_endo").rows() > 0, m.source, "lv_endo",
                   "the model has no tagged LV endocardium (mesh-from-image tags lv_endo, rv_endo, epi, base)");
  c.lv = cavity_topology(m.surfaces.at("lv_endo"), "lv_endo");
  if (m.surfaces.count("rv_endo") && m.surfaces.at("rv_endo").rows() > 0)
    c.rv = cavity_topology(m.surfaces.at("rv_endo"), "rv_endo");
  return c;
}

// The step that divides the smallest frame interval, at most dt_max.
double step_for(const std::vector<double>& times, double dt_max) {
  double interval = times[1] - times[0];
  for (std::size_t f = 2; f < times.size(); ++f) interval = std::min(interval, times[f] - times[f - 1]);
  return interval / std::ceil(interval / dt_max - 1e-9);
}

}  // namespace

SegmentationResult segment_sequence(const SegmentationModelInput& m, const std::vector<Image3<float>>& frames,
                                    const std::vector<double>& times, const SegmentationParams& p,
                                    const std::string& seq_source, const std::function<void(const SegmentedFrame&)>& frame_cb,
                                    const Checkpointing<SegmentationState>& ck) {
  PROHEART_ASSERT(m.mesh, "segment_sequence without a mesh");
  const TetMesh& mesh = *m.mesh;
  Stopwatch total;
  PROHEART_REQUIRE(frames.size() >= 2, seq_source, "frames",
                   "a sequence of " << frames.size() << " frame cannot be segmented in time: at least 2 frames needed");
  PROHEART_REQUIRE(frames.size() == times.size(), seq_source, "times_ms",
                   frames.size() << " frames but " << times.size() << " frame times");
  for (std::size_t f = 1; f < times.size(); ++f)
    PROHEART_REQUIRE(std::isfinite(times[f]) && times[f] > times[f - 1], seq_source, "times_ms",
                     "frame times must increase, got " << times[f - 1] << " then " << times[f] << " ms");
  PROHEART_REQUIRE(std::isfinite(p.dynamics.dt_ms) && p.dynamics.dt_ms > 0, "parameters", "dt_ms",
                   "must be > 0, got " << p.dynamics.dt_ms);
  const Cavities cav = cavities_of(m);
  const bool with_images = p.model != SegmentationModel::model_only;
  const bool active = p.model != SegmentationModel::passive;

  // Image forces (every frame prepared once) and the timing of the contraction.
  std::optional<ImageForceField> field;
  if (with_images) field.emplace(mesh, m.surfaces, frames, times, p.forces, seq_source);
  else
    for (std::size_t f = 0; f < frames.size(); ++f)
      PROHEART_REQUIRE(frames[f].geometry().same_grid(frames[0].geometry()), seq_source, "frame " + std::to_string(f),
                       "the frame's size or affine differs from frame 0's");
  const Vec3 lo = mesh.points.colwise().minCoeff().transpose() - Vec3::Constant(5),
             hi = mesh.points.colwise().maxCoeff().transpose() + Vec3::Constant(5);
  SegmentationResult R;
  R.es_time_ms = p.es_time_ms ? *p.es_time_ms : estimate_es_time(frames, times, lo, hi);
  ActiveModel am;
  if (active) am = build_active_model(m, p, times[0], R.es_time_ms);
  R.apd_ms = am.apd_ms;
  R.mean_activation_ms = am.mean_activation_ms;

  // The integrator: the image springs implicit (their stiffness in the factored matrix).
  DynamicsParams dp = p.dynamics;
  dp.dt_ms = step_for(times, p.dynamics.dt_ms);
  if (active) dp.elasticity.fibres = m.fibres;
  else if (m.fibres.rows() == mesh.tet_count()) dp.elasticity.fibres = m.fibres;
  if (field) dp.spring_stiffness = field->spring_stiffness();
  DynamicsStepper stepper(mesh, dp, m.source);
  R.dt_ms = dp.dt_ms;
  const Eigen::Index nd = 3 * mesh.point_count();
  const double total_volume = [&] {
    double s = 0;
    for (double v : stepper.geometry().volume) s += v;
    return s;
  }();

  auto load_at = [&](double t, const Eigen::VectorXd& U) {
    return field ? field->load(t, U) : Eigen::VectorXd(Eigen::VectorXd::Zero(nd));
  };
  Stopwatch clock;
  auto record = [&](double t) {
    SegmentedFrame f;
    f.time_ms = t;
    const Points P = stepper.positions();
    f.displacement = P - mesh.points;
    f.lv_volume_ml = cavity_volume(P, *cav.lv) / 1000;
    if (cav.rv) f.rv_volume_ml = cavity_volume(P, *cav.rv) / 1000;
    if (am.contraction) {
      double s = 0;
      for (std::size_t t2 = 0; t2 < am.contraction->sigma_kPa().size(); ++t2)
        s += am.contraction->sigma_kPa()[t2] * stepper.geometry().volume[t2];
      f.mean_sigma_kPa = s / total_volume;
    }
    f.force_confidence = field ? field->last_mean_confidence() : 0;
    f.wall_ms = clock.elapsed_ms();
    clock.reset();
    if (frame_cb) frame_cb(f);
    R.frames.push_back(std::move(f));
  };

  std::size_t first_frame = 1;
  if (const SegmentationState* S = ck.resume) {
    PROHEART_REQUIRE(S->frame >= 1 && S->frame < frames.size() && S->frames.size() == S->frame + 1 &&
                         (am.contraction ? S->sigma_kPa.size() == static_cast<std::size_t>(mesh.tet_count())
                                         : S->sigma_kPa.empty()),
                     seq_source, "checkpoint", "the segmentation's state does not fit this model, sequence and model kind");
    stepper.restore(S->stepper);
    if (am.contraction) am.contraction->set_sigma(S->sigma_kPa);
    if (field) field->restore(S->forces);
    R.frames = S->frames;
    R.steps = S->steps;
    first_frame = S->frame + 1;
    PROHEART_INFO("segmentation: resumed after frame " << S->frame << " (t = " << stepper.time_ms() << " ms)");
  } else {
    stepper.start(times[0], {}, {}, load_at(times[0], Eigen::VectorXd::Zero(nd)));
    record(times[0]);
  }
  double last_checkpoint_ms = stepper.time_ms();
  Progress progress("segment-sequence (" + segmentation_model_name(p.model) + ")", frames.size() - 1);
  for (std::size_t f = first_frame; f < frames.size(); ++f) {
    const long nsteps = std::lround((times[f] - times[f - 1]) / dp.dt_ms);
    for (long k = 0; k < nsteps; ++k) {
      const double t0 = stepper.time_ms();
      if (am.contraction) am.contraction->advance(t0, dp.dt_ms);
      const Eigen::VectorXd F = load_at(t0 + dp.dt_ms, stepper.displacement());
      stepper.step(F, am.contraction ? &am.contraction->sigma_kPa() : nullptr, {});
      ++R.steps;
    }
    record(stepper.time_ms());
    if (p.progress) progress.update(f);
    if (ck.enabled() && f + 1 < frames.size() && stepper.time_ms() >= last_checkpoint_ms + ck.interval_ms - 1e-9) {
      SegmentationState S;
      S.frame = f;
      S.steps = R.steps;
      S.stepper = stepper.state();
      if (am.contraction) S.sigma_kPa = am.contraction->sigma_kPa();
      if (field) S.forces = field->state();
      S.frames = R.frames;
      ck.save(S);
      last_checkpoint_ms = stepper.time_ms();
    }
  }
  if (p.progress) progress.finish();
  if (field && R.frames.back().force_confidence < 0.05)
    PROHEART_WARN("segmentation: the image forces are weak (mean confidence "
                  << R.frames.back().force_confidence
                  << "): few surface nodes see a boundary of the expected polarity; the model moved on its own");
  R.wall_ms = total.elapsed_ms();

  // Summary.
  nlohmann::json& s = R.summary;
  s["model"] = segmentation_model_name(p.model);
  s["nodes"] = mesh.point_count();
  s["tets"] = mesh.tet_count();
  s["frames"] = frames.size();
  s["dt_ms"] = R.dt_ms;
  s["steps"] = R.steps;
  s["integrator"] = stepper.describe();
  s["es_time_ms"] = R.es_time_ms;
  s["es_time_source"] = p.es_time_ms ? "given" : "estimated (frame most different from frame 0)";
  if (active) {
    s["contraction"] = {{"sigma0_kPa", p.contraction.sigma0_kPa},
                        {"k_atp_per_ms", p.contraction.k_atp_per_ms},
                        {"k_rs_per_ms", p.contraction.k_rs_per_ms},
                        {"activation", am.activation_source},
                        {"cv_mm_per_ms", p.cv_mm_per_ms},
                        {"mean_activation_ms", am.mean_activation_ms},
                        {"apd_ms", am.apd_ms}};
  }
  if (field) s["image_forces"] = field->describe();
  s["wall_ms"] = R.wall_ms;
  s["wall_ms_per_frame"] = R.wall_ms / static_cast<double>(frames.size() - 1);
  return R;
}

void write_segmentation_state(h5::File& f, const std::string& g, const SegmentationState& s) {
  f.create_group(g);
  f.write_attribute(g, "frame", static_cast<std::int64_t>(s.frame));
  f.write_attribute(g, "steps", static_cast<std::int64_t>(s.steps));
  write_dynamics_state(f, g + "/stepper", s.stepper);
  ckpt::write(f, g + "/sigma_kPa", s.sigma_kPa);
  const std::string fg = g + "/forces";
  f.create_group(fg);
  f.write_attribute(fg, "evaluations", static_cast<std::int64_t>(s.forces.evaluations));
  f.write_attribute(fg, "last_confidence", s.forces.last_confidence);
  f.write_attribute(fg, "last_search_ms", s.forces.last_search_ms);
  f.write_attribute(fg, "nodes", static_cast<std::int64_t>(s.forces.pull.rows()));
  if (s.forces.pull.rows() > 0) f.write_matrix(fg + "/pull", s.forces.pull);
  ckpt::write(f, fg + "/confidence", s.forces.confidence);
  for (std::size_t k = 0; k < s.frames.size(); ++k) {
    const SegmentedFrame& fr = s.frames[k];
    const std::string kg = g + "/frames/" + std::to_string(k);
    f.create_group(kg);
    f.write_matrix(kg + "/displacement", fr.displacement);
    ckpt::write(f, kg + "/values", std::vector<double>{fr.time_ms, fr.lv_volume_ml, fr.rv_volume_ml, fr.mean_sigma_kPa,
                                                       fr.force_confidence, fr.wall_ms});
  }
}

SegmentationState read_segmentation_state(const h5::File& f, const std::string& g, Eigen::Index n, Eigen::Index m) {
  PROHEART_REQUIRE(f.is_group(g), f.name(), g, "missing group: not a checkpoint of a segmentation");
  SegmentationState s;
  const std::int64_t frame = f.read_int_attribute(g, "frame");
  PROHEART_REQUIRE(frame >= 1 && frame < (1 << 24), f.name(), g + "/@frame", "bad frame " << frame);
  s.frame = static_cast<std::size_t>(frame);
  s.steps = f.read_int_attribute(g, "steps");
  s.stepper = read_dynamics_state(f, g + "/stepper", 3 * n);
  s.sigma_kPa = ckpt::read_doubles(f, g + "/sigma_kPa");
  PROHEART_REQUIRE(s.sigma_kPa.empty() || s.sigma_kPa.size() == static_cast<std::size_t>(m), f.name(), g + "/sigma_kPa",
                   "expected " << m << " values (one per tet)");
  const std::string fg = g + "/forces";
  s.forces.evaluations = f.read_int_attribute(fg, "evaluations");
  s.forces.last_confidence = f.read_double_attribute(fg, "last_confidence");
  s.forces.last_search_ms = f.read_double_attribute(fg, "last_search_ms");
  const std::int64_t nodes = f.read_int_attribute(fg, "nodes");
  if (nodes > 0) s.forces.pull = f.read_matrix<double, 3>(fg + "/pull", static_cast<Eigen::Index>(nodes));
  s.forces.confidence = ckpt::read_doubles(f, fg + "/confidence", nodes);
  for (std::size_t k = 0; k <= s.frame; ++k) {
    const std::string kg = g + "/frames/" + std::to_string(k);
    SegmentedFrame fr;
    fr.displacement = f.read_matrix<double, 3>(kg + "/displacement", n);
    const std::vector<double> v = ckpt::read_doubles(f, kg + "/values", 6);
    fr.time_ms = v[0], fr.lv_volume_ml = v[1], fr.rv_volume_ml = v[2], fr.mean_sigma_kPa = v[3];
    fr.force_confidence = v[4], fr.wall_ms = v[5];
    s.frames.push_back(std::move(fr));
  }
  return s;
}

}  // namespace proheart
