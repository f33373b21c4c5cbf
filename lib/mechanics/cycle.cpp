#include "mechanics/cycle.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <optional>

#include "core/error.h"
#include "core/hdf5.h"
#include "core/log.h"

namespace proheart {

std::string phase_name(CyclePhase p) {
  switch (p) {
    case CyclePhase::filling: return "filling";
    case CyclePhase::isovolumetric_contraction: return "isovolumetric_contraction";
    case CyclePhase::ejection: return "ejection";
    case CyclePhase::isovolumetric_relaxation: return "isovolumetric_relaxation";
  }
  return "?";
}

VentricleCircuit default_rv_circuit() {
  VentricleCircuit rv;
  rv.atrial_kPa = 5 * kPaPerMmHg;
  rv.arterial_kPa = 12 * kPaPerMmHg;
  rv.resistance_kPa_ms_per_mm3 = 0.1 * kPaPerMmHg;
  rv.compliance_mm3_per_kPa = 4000.0 / kPaPerMmHg;
  rv.impedance_kPa_ms_per_mm3 = 0.02 * kPaPerMmHg;
  return rv;
}

namespace {

/// One ventricle's state through the beat.
struct Ventricle {
  std::string name;
  VentricleCircuit circuit;
  CavityTopology topo;
  CyclePhase phase = CyclePhase::filling;
  double volume = 0;          ///< at the current configuration (mm^3)
  Eigen::VectorXd grad;       ///< 3N dV/dx at the current configuration
  Eigen::VectorXd load;       ///< 3N force of a unit pressure (mm^2): endocardium + valve plane
  Triangles wall;             ///< the endocardium oriented out of the cavity (into the wall)
  std::vector<std::pair<int, double>> valve_reaction;  ///< nodes carrying the closed valve plane's load, weights sum 1
  double pressure = 0;        ///< cavity pressure (kPa)
  double arterial = 0;        ///< Windkessel state p_a (kPa)
  double held_volume = 0;     ///< target of an isovolumetric phase
  int coupling = -1;          ///< index in this step's couplings, -1 if the pressure is prescribed
  double kappa = 0;           ///< Windkessel: 1 / (C/dt + 1/R)
};

void check_circuit(const VentricleCircuit& c, const std::string& src, const std::string& w) {
  auto pos = [&](double v, const char* f, bool zero) {
    PROHEART_REQUIRE(std::isfinite(v) && (zero ? v >= 0 : v > 0), src, w + "." + f,
                     "must be " << (zero ? ">= 0" : "> 0") << ", got " << v);
  };
  pos(c.atrial_kPa, "atrial_kPa", true);
  pos(c.arterial_kPa, "arterial_kPa", false);
  PROHEART_REQUIRE(c.arterial_kPa > c.atrial_kPa, src, w + ".arterial_kPa",
                   "must exceed the atrial pressure (" << c.atrial_kPa << " kPa), got " << c.arterial_kPa);
  if (c.windkessel) {
    pos(c.resistance_kPa_ms_per_mm3, "resistance_kPa_ms_per_mm3", false);
    pos(c.compliance_mm3_per_kPa, "compliance_mm3_per_kPa", false);
    pos(c.impedance_kPa_ms_per_mm3, "impedance_kPa_ms_per_mm3", true);
  }
}

Eigen::VectorXd flat(const Points& G) {
  Eigen::VectorXd g(3 * G.rows());
  for (Eigen::Index i = 0; i < G.rows(); ++i)
    for (int a = 0; a < 3; ++a) g[3 * i + a] = G(i, a);
  return g;
}

void measure(Ventricle& v, const Points& P) {
  v.grad = flat(cavity_volume_gradient(P, v.topo, &v.volume));
  // The pressure on the endocardium, and the equal and opposite load of the closed valve plane
  // carried by the basal ring around the opening: no net force on the heart.
  v.load = Eigen::VectorXd::Zero(v.grad.size());
  add_pressure_forces(P, v.wall, 1.0, v.load);
  Vec3 net = Vec3::Zero();
  for (Eigen::Index i = 0; i < P.rows(); ++i) net += v.load.segment<3>(3 * i);
  for (const auto& [node, w] : v.valve_reaction) v.load.segment<3>(3 * node) -= w * net;
}

Triangles flipped(const Triangles& F) {
  Triangles W = F;
  W.col(1) = F.col(2);
  W.col(2) = F.col(1);
  return W;
}

/// The base nodes within 1.5 times the opening's radius of its centre (at rest), weighted by
/// their share of the base area: where the valve plane's load goes. Falls back to the rim of
/// the opening when the model has no base surface.
/// The nodes of `tris` weighted by their share of its area (weights sum to 1).
std::vector<std::pair<int, double>> area_weights(const Points& X, const Triangles& tris) {
  std::map<int, double> area;
  double total = 0;
  for (Eigen::Index t = 0; t < tris.rows(); ++t) {
    const Vec3 a = X.row(tris(t, 0)).transpose(), b = X.row(tris(t, 1)).transpose(), c = X.row(tris(t, 2)).transpose();
    const double A = 0.5 * (b - a).cross(c - a).norm();
    for (int j = 0; j < 3; ++j) area[tris(t, j)] += A / 3;
    total += A;
  }
  std::vector<std::pair<int, double>> w;
  for (const auto& [n, a] : area) w.emplace_back(n, a / total);
  return w;
}

std::vector<std::pair<int, double>> annulus_weights(const Points& X, const CavityTopology& topo,
                                                    const Triangles* base) {
  std::vector<std::pair<int, double>> w;
  std::map<int, double> area;
  for (const auto& loop : topo.loops) {
    Vec3 c = Vec3::Zero();
    for (int v : loop) c += X.row(v).transpose();
    c /= static_cast<double>(loop.size());
    double r = 0;
    for (int v : loop) r = std::max(r, (X.row(v).transpose() - c).norm());
    if (base) {
      for (Eigen::Index t = 0; t < base->rows(); ++t) {
        const Vec3 a = X.row((*base)(t, 0)).transpose(), b = X.row((*base)(t, 1)).transpose(),
                   d = X.row((*base)(t, 2)).transpose();
        const double A = 0.5 * (b - a).cross(d - a).norm();
        for (int j = 0; j < 3; ++j)
          if ((X.row((*base)(t, j)).transpose() - c).norm() <= 1.5 * r) area[(*base)(t, j)] += A / 3;
      }
    }
  }
  if (area.empty())
    for (const auto& loop : topo.loops)
      for (int v : loop) area[v] += 1.0;
  double total = 0;
  for (const auto& [n, a] : area) total += a;
  for (const auto& [n, a] : area) w.emplace_back(n, a / total);
  return w;
}


}  // namespace

BeatResult run_beat(const HeartGeometry& heart, const DynamicsParams& dynamics, const ContractionParams& contraction,
                    const DepolarisationIntervals& intervals, const CycleParams& cycle, const BeatSettings& settings,
                    const std::function<void(const BeatFrame&)>& frame) {
  PROHEART_ASSERT(heart.mesh, "run_beat without a mesh");
  const TetMesh& mesh = *heart.mesh;
  const std::string& src = heart.source;
  PROHEART_REQUIRE(std::isfinite(settings.duration_ms) && settings.duration_ms > 0, "scene", "duration_ms",
                   "must be > 0, got " << settings.duration_ms);
  PROHEART_REQUIRE(std::isfinite(settings.save_interval_ms) && settings.save_interval_ms >= 0, "scene",
                   "outputs.save_interval_ms", "must be >= 0, got " << settings.save_interval_ms);
  const double dt = dynamics.dt_ms;
  const double nsteps_real = std::ceil(settings.duration_ms / dt - 1e-9);
  PROHEART_REQUIRE(nsteps_real <= 1e7, "scene", "mechanics.dt_ms",
                   nsteps_real << " steps for " << settings.duration_ms << " ms is too many (at most 1e7)");
  const long nsteps = static_cast<long>(nsteps_real);
  auto t_start = std::chrono::steady_clock::now();

  // Ventricles.
  std::vector<Ventricle> vents;
  if (settings.cycle) {
    PROHEART_REQUIRE(heart.surfaces.count("lv_endo") && heart.surfaces.at("lv_endo").rows() > 0, src, "lv_endo",
                     "a cardiac cycle needs the tagged LV endocardium (label-mesh tags it)");
    auto add = [&](const std::string& name, const VentricleCircuit& circuit) {
      check_circuit(circuit, "scene", "cycle." + name);
      const Triangles& endo = heart.surfaces.at(name + "_endo");
      Ventricle v;
      v.name = name;
      v.circuit = circuit;
      v.topo = cavity_topology(endo, name + "_endo");
      v.wall = flipped(endo);
      vents.push_back(std::move(v));
    };
    add("lv", cycle.lv);
    if (heart.surfaces.count("rv_endo") && heart.surfaces.at("rv_endo").rows() > 0) add("rv", cycle.rv);
    if (cycle.mode == CycleParams::Mode::schedule)
      for (int k = 1; k < 4; ++k)
        PROHEART_REQUIRE(cycle.schedule_ms[k] > cycle.schedule_ms[k - 1] && cycle.schedule_ms[0] >= 0, "scene",
                         "cycle.schedule_ms", "the four phase start times must be >= 0 and increasing");
  }
  // Basal springs.
  DynamicsParams dp = dynamics;
  if (settings.base_stiffness_kPa_per_mm > 0) {
    PROHEART_REQUIRE(heart.surfaces.count("base") && heart.surfaces.at("base").rows() > 0, src, "base",
                     "the basal springs need the tagged base surface (or set mechanics.base_stiffness_kPa_per_mm 0)");
    dp.spring_stiffness = area_springs(mesh.points, heart.surfaces.at("base"), settings.base_stiffness_kPa_per_mm);
  }
  DynamicsStepper stepper(mesh, dp, src);
  std::optional<Contraction> contr;
  if (settings.active) contr.emplace(mesh, contraction, intervals, "scene");

  BeatResult R;
  R.describe = stepper.describe();
  const Eigen::Index nd = 3 * mesh.point_count();
  const double total_volume = [&] {
    double s = 0;
    for (double v : stepper.geometry().volume) s += v;
    return s;
  }();
  // Volume-weighted mean active stress (kPa).
  auto mean_sigma = [&] {
    double s = 0;
    if (contr)
      for (std::size_t t2 = 0; t2 < contr->sigma_kPa().size(); ++t2)
        s += contr->sigma_kPa()[t2] * stepper.geometry().volume[t2];
    return s / total_volume;
  };
  auto record = [&](double t) {
    R.times_ms.push_back(t);
    for (const auto& v : vents) {
      (v.name == "lv" ? R.lv_volume_mm3 : R.rv_volume_mm3).push_back(v.volume);
      (v.name == "lv" ? R.lv_pressure_kPa : R.rv_pressure_kPa).push_back(v.pressure);
      (v.name == "lv" ? R.lv_arterial_kPa : R.rv_arterial_kPa).push_back(v.arterial);
      (v.name == "lv" ? R.lv_phase : R.rv_phase).push_back(v.phase);
    }
    R.mean_sigma_kPa.push_back(mean_sigma());
  };
  double next_save = 0;
  auto save = [&](double t) {
    if (!frame || settings.save_interval_ms <= 0 || t + 1e-9 * dt < next_save) return;
    BeatFrame f;
    f.time_ms = t;
    f.displacement = stepper.positions() - mesh.points;
    f.sigma_kPa = contr ? contr->sigma_kPa() : std::vector<double>(static_cast<std::size_t>(mesh.tet_count()), 0.0);
    frame(f);
    while (next_save <= t + 1e-9 * dt) next_save += settings.save_interval_ms;
  };

  const Checkpointing<BeatState>& ck = settings.checkpointing;
  const BeatState* resume = ck.resume;
  // Start: the equilibrium under the atrial pressures (preload), or rest.
  Points P = mesh.points;
  const Triangles* base = heart.surfaces.count("base") ? &heart.surfaces.at("base") : nullptr;
  for (auto& v : vents)
    v.valve_reaction = cycle.valve_load == CycleParams::ValveLoad::annulus ? annulus_weights(P, v.topo, base)
                                                                    : area_weights(P, v.topo.surface);
  for (auto& v : vents) {
    measure(v, P);
    v.pressure = v.circuit.atrial_kPa;
    v.arterial = v.circuit.arterial_kPa;
  }
  // The nodal load of the ventricles' current pressures at their current walls (mN).
  auto pressure_load = [&] {
    Eigen::VectorXd F = Eigen::VectorXd::Zero(nd);
    for (const auto& v : vents) F += v.pressure * v.load;
    return F;
  };
  Eigen::VectorXd F0 = Eigen::VectorXd::Zero(nd);
  long first_step = 0;
  if (resume) {
    // From a checkpoint: the state replaces the preload and the first steps.
    PROHEART_REQUIRE(resume->ventricles.size() == vents.size() &&
                         (contr ? resume->sigma_kPa.size() == static_cast<std::size_t>(mesh.tet_count())
                                : resume->sigma_kPa.empty()) &&
                         resume->step >= 0 && resume->step <= nsteps,
                     src, "checkpoint", "the beat's state does not fit this model and scene");
    stepper.restore(resume->stepper);
    if (contr) contr->set_sigma(resume->sigma_kPa);
    for (std::size_t j = 0; j < vents.size(); ++j) {
      const auto& r = resume->ventricles[j];
      vents[j].phase = static_cast<CyclePhase>(r.phase);
      vents[j].pressure = r.pressure_kPa;
      vents[j].arterial = r.arterial_kPa;
      vents[j].held_volume = r.held_volume_mm3;
    }
    P = stepper.positions();
    for (auto& v : vents) measure(v, P);
    const std::string describe = R.describe;
    R = resume->record;
    R.describe = describe;
    next_save = resume->next_save_ms;
    first_step = resume->step;
    PROHEART_INFO("mechanics: resumed the beat at step " << first_step << " (t = " << stepper.time_ms() << " ms)");
  } else if (!vents.empty() && cycle.preload) {
    // The pressures follow the wall: a few passes reach the loaded equilibrium.
    Eigen::VectorXd U0;
    for (int pass = 0; pass < 4; ++pass) {
      F0 = pressure_load();
      std::vector<double> none;
      U0 = stepper.solve_static(F0, {}, none);
      P = mesh.points + U0.reshaped<Eigen::RowMajor>(mesh.point_count(), 3);
      for (auto& v : vents) measure(v, P);
    }
    F0 = pressure_load();
    stepper.start(0.0, U0, {}, F0);
    // The linear preload is not the corotational equilibrium: settle under the same pressures,
    // with no contraction and no valve logic, before the beat's clock starts (otherwise the
    // start's transient opens and closes valves in the first milliseconds).
    if (dp.corotational) {
      const long settle = static_cast<long>(std::ceil(cycle.settle_ms / dt));
      for (long k = 0; k < settle; ++k) {
        stepper.step(pressure_load(), nullptr, {});
        P = stepper.positions();
        for (auto& v : vents) measure(v, P);
      }
      F0 = pressure_load();
      stepper.start(0.0, stepper.displacement(), stepper.velocity(), F0);
      PROHEART_DEBUG("mechanics: settled the preload for " << cycle.settle_ms << " ms: max velocity "
                                                           << stepper.velocity().cwiseAbs().maxCoeff() << " mm/ms");
    }
  }
  if (!resume) {
    record(0.0);
    save(0.0);
  }
  auto state = [&](long steps_done) {
    BeatState S;
    S.step = steps_done;
    S.next_save_ms = next_save;
    S.stepper = stepper.state();
    if (contr) S.sigma_kPa = contr->sigma_kPa();
    for (const auto& v : vents)
      S.ventricles.push_back({static_cast<int>(v.phase), v.pressure, v.arterial, v.held_volume});
    S.record = R;
    return S;
  };
  double last_checkpoint_ms = stepper.time_ms();
  auto transition = [&](Ventricle& v, CyclePhase to, double t) {
    v.phase = to;
    if (to == CyclePhase::isovolumetric_contraction || to == CyclePhase::isovolumetric_relaxation)
      v.held_volume = v.volume;
    R.transitions.emplace_back(t, v.name + ": " + phase_name(to));
    PROHEART_DEBUG("mechanics: t = " << t << " ms: " << v.name << " -> " << phase_name(to) << " (V "
                                     << v.volume / 1000 << " mL, p " << v.pressure / kPaPerMmHg << " mmHg)");
  };
  Progress progress("mechanics", static_cast<std::size_t>(nsteps));
  std::vector<CavityCoupling> couplings;
  for (long k = first_step; k < nsteps; ++k) {
    const double t0 = stepper.time_ms(), t1 = t0 + dt;
    if (contr) contr->advance(t0, dt);
    if (cycle.mode == CycleParams::Mode::schedule)
      for (auto& v : vents) {
        int ph = 0;
        for (int s = 0; s < 4; ++s)
          if (t1 >= cycle.schedule_ms[static_cast<std::size_t>(s)]) ph = (s + 1) % 4;
        if (static_cast<int>(v.phase) != ph) transition(v, static_cast<CyclePhase>(ph), t0);
      }
    // Loads and couplings of this step.
    Eigen::VectorXd F = Eigen::VectorXd::Zero(nd);
    couplings.clear();
    for (auto& v : vents) {
      v.coupling = -1;
      switch (v.phase) {
        case CyclePhase::filling: F += v.circuit.atrial_kPa * v.load; break;
        case CyclePhase::isovolumetric_contraction:
        case CyclePhase::isovolumetric_relaxation:
          v.coupling = static_cast<int>(couplings.size());
          couplings.push_back({v.grad, v.load, 0.0, v.held_volume - v.volume});
          break;
        case CyclePhase::ejection:
          if (!v.circuit.windkessel) {
            F += v.circuit.arterial_kPa * v.load;
          } else {
            const auto& c = v.circuit;
            v.kappa = 1.0 / (c.compliance_mm3_per_kPa / dt + 1.0 / c.resistance_kPa_ms_per_mm3);
            const double zk = v.kappa + c.impedance_kPa_ms_per_mm3;
            v.coupling = static_cast<int>(couplings.size());
            couplings.push_back({v.grad, v.load, dt / zk, v.kappa * c.compliance_mm3_per_kPa * v.arterial / zk});
          }
          break;
      }
    }
    const std::vector<double> p = stepper.step(F, contr ? &contr->sigma_kPa() : nullptr, couplings);
    // Systole starts when the contraction rises: a relaxing or passive ventricle whose volume
    // dips (the elastic recoil of late filling) does not close its inflow valve.
    const bool rising = mean_sigma() > R.mean_sigma_kPa.back() + 1e-9;
    P = stepper.positions();
    for (auto& v : vents) {
      const double v_old = v.volume;
      if (v.coupling >= 0) {
        const auto& c = couplings[static_cast<std::size_t>(v.coupling)];
        v.pressure = p[static_cast<std::size_t>(v.coupling)];
        if (v.phase == CyclePhase::ejection) {
          const double q = -(c.d - c.c * v.pressure) / dt;  // outflow of the linearised volume change
          v.arterial = v.pressure - v.circuit.impedance_kPa_ms_per_mm3 * q;
        }
      } else {
        v.pressure = v.phase == CyclePhase::filling ? v.circuit.atrial_kPa : v.circuit.arterial_kPa;
      }
      measure(v, P);
      if (cycle.mode != CycleParams::Mode::valves) continue;
      const double flow = (v.volume - v_old) / dt;  // mm^3/ms, > 0 filling
      const double tol = cycle.flow_tolerance_mm3_per_ms;
      switch (v.phase) {
        case CyclePhase::filling:  // the atrio-ventricular valve closes as systole starts
          if (flow < -tol && rising) transition(v, CyclePhase::isovolumetric_contraction, t1);
          break;
        case CyclePhase::isovolumetric_contraction:
          if (v.pressure >= v.arterial) transition(v, CyclePhase::ejection, t1);
          break;
        case CyclePhase::ejection:
          if (flow > tol) transition(v, CyclePhase::isovolumetric_relaxation, t1);
          break;
        case CyclePhase::isovolumetric_relaxation:
          if (v.pressure <= v.circuit.atrial_kPa) transition(v, CyclePhase::filling, t1);
          break;
      }
    }
    record(t1);
    if (log_level() == LogLevel::debug && std::fmod(t1 + 0.5 * dt, 10.0) < dt) {
      std::ostringstream os;
      os << "mechanics: t = " << t1 << " ms";
      for (const auto& v : vents)
        os << "; " << v.name << " " << phase_name(v.phase) << " V " << v.volume / 1000 << " mL p "
           << v.pressure / kPaPerMmHg << " mmHg (arterial " << v.arterial / kPaPerMmHg << ")";
      os << "; mean sigma_c " << R.mean_sigma_kPa.back() << " kPa, max |u| " << stepper.displacement().cwiseAbs().maxCoeff()
         << " mm";
      PROHEART_DEBUG(os.str());
    }
    save(t1);
    if (settings.progress) progress.update(static_cast<std::size_t>(k + 1));
    if (settings.stop_after_lv_ejection && !vents.empty() &&
        vents[0].phase == CyclePhase::isovolumetric_relaxation)
      break;
    if (ck.enabled() && k + 1 < nsteps && t1 >= last_checkpoint_ms + ck.interval_ms - 1e-9 * dt) {
      ck.save(state(k + 1));
      last_checkpoint_ms = t1;
    }
  }
  if (settings.progress) progress.finish();
  R.steps = stepper.steps();
  R.factorisations = stepper.factorisations();
  R.steps_with_inverted_tets = stepper.steps_with_inverted_tets();
  R.max_inverted_tets = stepper.max_inverted_tets();
  auto ef = [](const std::vector<double>& V) {
    if (V.empty()) return 0.0;
    const double hi = *std::max_element(V.begin(), V.end()), lo = *std::min_element(V.begin(), V.end());
    return hi > 0 ? 100.0 * (hi - lo) / hi : 0.0;
  };
  R.lv_ef_percent = ef(R.lv_volume_mm3);
  R.rv_ef_percent = ef(R.rv_volume_mm3);
  R.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();
  return R;
}

void write_beat_state(h5::File& f, const std::string& g, const BeatState& s) {
  f.create_group(g);
  f.write_attribute(g, "step", static_cast<std::int64_t>(s.step));
  f.write_attribute(g, "next_save_ms", s.next_save_ms);
  write_dynamics_state(f, g + "/stepper", s.stepper);
  ckpt::write(f, g + "/sigma_kPa", s.sigma_kPa);
  std::vector<double> vs;
  for (const auto& v : s.ventricles) vs.insert(vs.end(), {static_cast<double>(v.phase), v.pressure_kPa, v.arterial_kPa, v.held_volume_mm3});
  ckpt::write(f, g + "/ventricles", vs);
  const BeatResult& r = s.record;
  const std::string rg = g + "/record";
  f.create_group(rg);
  ckpt::write(f, rg + "/times_ms", r.times_ms);
  ckpt::write(f, rg + "/lv_volume_mm3", r.lv_volume_mm3);
  ckpt::write(f, rg + "/rv_volume_mm3", r.rv_volume_mm3);
  ckpt::write(f, rg + "/lv_pressure_kPa", r.lv_pressure_kPa);
  ckpt::write(f, rg + "/rv_pressure_kPa", r.rv_pressure_kPa);
  ckpt::write(f, rg + "/lv_arterial_kPa", r.lv_arterial_kPa);
  ckpt::write(f, rg + "/rv_arterial_kPa", r.rv_arterial_kPa);
  auto phases = [](const std::vector<CyclePhase>& p) {
    std::vector<int> o;
    for (auto x : p) o.push_back(static_cast<int>(x));
    return o;
  };
  ckpt::write(f, rg + "/lv_phase", phases(r.lv_phase));
  ckpt::write(f, rg + "/rv_phase", phases(r.rv_phase));
  ckpt::write(f, rg + "/mean_sigma_kPa", r.mean_sigma_kPa);
  nlohmann::json tr = nlohmann::json::array();
  for (const auto& [t, what] : r.transitions) tr.push_back({t, what});
  f.write_attribute(rg, "transitions", tr.dump());
}

BeatState read_beat_state(const h5::File& f, const std::string& g, Eigen::Index n, Eigen::Index m) {
  PROHEART_REQUIRE(f.is_group(g), f.name(), g, "missing group: no beat state");
  BeatState s;
  s.step = f.read_int_attribute(g, "step");
  s.next_save_ms = f.read_double_attribute(g, "next_save_ms");
  s.stepper = read_dynamics_state(f, g + "/stepper", 3 * n);
  s.sigma_kPa = ckpt::read_doubles(f, g + "/sigma_kPa");
  PROHEART_REQUIRE(s.sigma_kPa.empty() || s.sigma_kPa.size() == static_cast<std::size_t>(m), f.name(), g + "/sigma_kPa",
                   "expected " << m << " values (one per tet), got " << s.sigma_kPa.size());
  const std::vector<double> vs = ckpt::read_doubles(f, g + "/ventricles");
  PROHEART_REQUIRE(vs.size() % 4 == 0 && vs.size() <= 8, f.name(), g + "/ventricles", "expected 4 values per ventricle");
  for (std::size_t j = 0; j < vs.size(); j += 4) {
    PROHEART_REQUIRE(vs[j] >= 0 && vs[j] <= 3, f.name(), g + "/ventricles", "bad phase " << vs[j]);
    s.ventricles.push_back({static_cast<int>(vs[j]), vs[j + 1], vs[j + 2], vs[j + 3]});
  }
  const std::string rg = g + "/record";
  BeatResult& r = s.record;
  r.times_ms = ckpt::read_doubles(f, rg + "/times_ms");
  const long k = static_cast<long>(r.times_ms.size());
  const long kl = s.ventricles.size() >= 1 ? k : 0, kr = s.ventricles.size() >= 2 ? k : 0;
  r.lv_volume_mm3 = ckpt::read_doubles(f, rg + "/lv_volume_mm3", kl);
  r.rv_volume_mm3 = ckpt::read_doubles(f, rg + "/rv_volume_mm3", kr);
  r.lv_pressure_kPa = ckpt::read_doubles(f, rg + "/lv_pressure_kPa", kl);
  r.rv_pressure_kPa = ckpt::read_doubles(f, rg + "/rv_pressure_kPa", kr);
  r.lv_arterial_kPa = ckpt::read_doubles(f, rg + "/lv_arterial_kPa", kl);
  r.rv_arterial_kPa = ckpt::read_doubles(f, rg + "/rv_arterial_kPa", kr);
  for (int p : ckpt::read_ints(f, rg + "/lv_phase", kl)) r.lv_phase.push_back(static_cast<CyclePhase>(p & 3));
  for (int p : ckpt::read_ints(f, rg + "/rv_phase", kr)) r.rv_phase.push_back(static_cast<CyclePhase>(p & 3));
  r.mean_sigma_kPa = ckpt::read_doubles(f, rg + "/mean_sigma_kPa", k);
  PROHEART_REQUIRE(k > 0, f.name(), rg + "/times_ms", "an empty record");
  try {
    for (const auto& e : nlohmann::json::parse(f.read_string_attribute(rg, "transitions")))
      r.transitions.emplace_back(e.at(0).get<double>(), e.at(1).get<std::string>());
  } catch (const nlohmann::json::exception& e) {
    throw InputError(f.name(), rg + "/@transitions", std::string("invalid: ") + e.what());
  }
  return s;
}

double calibrate_sigma0(const HeartGeometry& heart, const DynamicsParams& dynamics, ContractionParams contraction,
                        const DepolarisationIntervals& intervals, const CycleParams& cycle, BeatSettings settings,
                        double target, double tol, double* ef_reached, int* runs, double sigma_max) {
  PROHEART_REQUIRE(std::isfinite(target) && target > 0 && target < 100, "scene", "mechanics.target_ef_percent",
                   "must be in (0, 100) %, got " << target);
  PROHEART_REQUIRE(settings.cycle && settings.active, "scene", "mechanics.target_ef_percent",
                   "calibrating sigma0 to an ejection fraction needs an active cardiac cycle");
  settings.save_interval_ms = 0;
  settings.progress = false;
  settings.checkpointing = {};  // the trial beats are not checkpointed (the result is)
  settings.stop_after_lv_ejection = cycle.mode == CycleParams::Mode::valves;
  int n = 0;
  // A beat that fails numerically (tets inverted beyond the tolerance) is taken as too strong a
  // contraction: the search stays below the smallest failing sigma0 (fail_at). A heart that
  // cannot reach the target before failing is an InputError saying so.
  double fail_at = std::numeric_limits<double>::infinity();
  std::string fail_why;
  auto ef_of = [&](double s0) -> std::optional<double> {
    contraction.sigma0_kPa = s0;
    ++n;
    try {
      const double e = run_beat(heart, dynamics, contraction, intervals, cycle, settings).lv_ef_percent;
      PROHEART_INFO("calibration: sigma0 " << s0 << " kPa -> LV EF " << e << " %");
      return e;
    } catch (const NumericalError& err) {
      PROHEART_INFO("calibration: sigma0 " << s0 << " kPa -> numerical failure, taken as too strong (" << err.what() << ")");
      if (s0 < fail_at) fail_at = s0, fail_why = err.what();
      return std::nullopt;
    }
  };
  // Bracket [lo, hi] with EF(lo) < target < EF(hi), then regula falsi (Illinois) inside it;
  // bisection while an end of the bracket has failed.
  double lo = 0, ef_lo = 0, hi = std::max(contraction.sigma0_kPa, 1.0);
  std::optional<double> r = ef_of(hi);
  for (;;) {
    if (!r) {  // too strong: halve the step toward the last sigma0 that ran
      hi = 0.5 * (lo + hi);
      PROHEART_REQUIRE(hi - lo > 0.5, "scene", "mechanics.target_ef_percent",
                       "an LV EF of " << target << " % is not reached before the mechanics fails: EF " << ef_lo
                                      << " % at sigma0 " << lo << " kPa, a numerical failure at " << fail_at
                                      << " kPa (" << fail_why << ")");
      r = ef_of(hi);
      continue;
    }
    if (*r >= target || std::abs(*r - target) <= tol) break;
    lo = hi, ef_lo = *r;
    double next = std::min(sigma_max, hi * std::clamp(target / std::max(*r, 1.0) * 1.2, 1.3, 4.0));
    if (next >= fail_at) next = 0.5 * (hi + fail_at);
    PROHEART_REQUIRE(lo < sigma_max, "scene", "mechanics.target_ef_percent",
                     "an LV EF of " << target << " % is not reached with sigma0 up to " << sigma_max
                                    << " kPa (reached " << ef_lo << " %)");
    PROHEART_REQUIRE(next - lo > 0.5, "scene", "mechanics.target_ef_percent",
                     "an LV EF of " << target << " % is not reached before the mechanics fails: EF " << ef_lo
                                    << " % at sigma0 " << lo << " kPa, a numerical failure at " << fail_at << " kPa ("
                                    << fail_why << ")");
    hi = next;
    r = ef_of(hi);
  }
  double ef_hi = *r;
  double best = hi, ef_best = ef_hi;
  bool hi_known = true;  // false once a trial inside the bracket failed: bisect until one runs
  int side = 0;
  for (int it = 0; it < 30 && std::abs(ef_best - target) > tol; ++it) {
    const double s = hi_known ? lo + (target - ef_lo) * (hi - lo) / (ef_hi - ef_lo) : 0.5 * (lo + hi);
    const std::optional<double> e = ef_of(s);
    if (!e) {
      hi = s, hi_known = false, side = 0;
      PROHEART_REQUIRE(hi - lo > 0.5, "scene", "mechanics.target_ef_percent",
                       "an LV EF of " << target << " % is not reached before the mechanics fails: EF " << ef_lo
                                      << " % at sigma0 " << lo << " kPa, a numerical failure at " << fail_at << " kPa ("
                                      << fail_why << ")");
      continue;
    }
    best = s, ef_best = *e;
    if (*e < target) {
      lo = s, ef_lo = *e;
      if (side == -1 && hi_known) ef_hi = target + (ef_hi - target) / 2;
      side = -1;
      PROHEART_REQUIRE(hi_known || hi - lo > 0.5, "scene", "mechanics.target_ef_percent",
                       "an LV EF of " << target << " % is not reached before the mechanics fails: EF " << ef_lo
                                      << " % at sigma0 " << lo << " kPa, a numerical failure at " << fail_at << " kPa ("
                                      << fail_why << ")");
    } else {
      hi = s, ef_hi = *e, hi_known = true;
      if (side == 1) ef_lo = target - (target - ef_lo) / 2;
      side = 1;
    }
  }
  if (ef_reached) *ef_reached = ef_best;
  if (runs) *runs = n;
  return best;
}

}  // namespace proheart
