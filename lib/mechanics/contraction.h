#pragma once
// The seed's contraction law (Sermesant's thesis, section 4): a per-tet active fibre stress
// sigma_c (kPa) driven by the electrical activity through
//
//   d sigma_c / dt = sigma0 |u|+ - |u| sigma_c,
//
// where u is not the raw action potential but the seed's control variable: u = +k_ATP while
// the cell is depolarised (ATP binding: sigma_c rises toward sigma0 at rate k_ATP) and
// u = -k_RS while it is repolarised (calcium re-uptake: sigma_c relaxes to 0 at rate k_RS).
// A tet's u is the depolarised fraction phi of its four nodes blended between the two,
// u = phi k_ATP - (1 - phi) k_RS, so the drive is continuous as a front crosses the tet.
// With u constant over a step the ODE is linear and is integrated exactly
// (sigma <- target + (sigma - target) exp(-|u| dt)): no step limit, sigma stays in [0, sigma0].
//
// The depolarised intervals come from the electrophysiology: [activation, repolarisation) of
// each node from an Aliev-Panfilov run (threshold crossings of u), or from eikonal activation
// times with an action-potential shape of fixed duration (activation + APD). ActivationSource
// records which, for the run's summary.

#include <string>
#include <vector>

#include "tetmesh/tet_mesh.h"

namespace proheart {

struct ContractionParams {
  double sigma0_kPa = 100.0;    ///< contractility: the plateau of sigma_c (kPa, >= 0); LV EF ~55 % on the sample heart
  double k_atp_per_ms = 0.05;   ///< contraction rate while depolarised (1/ms, > 0): tau 20 ms
  double k_rs_per_ms = 0.05;    ///< relaxation rate while repolarised (1/ms, > 0): tau 20 ms
  /// #M per-tet multipliers of sigma0 (>= 0: a scar or ischemic zone contracts less), or empty.
  std::vector<double> tet_scale;
};

/// When each node is depolarised (one beat): [activation_ms, repolarisation_ms), -1 for an
/// activation that did not happen (never depolarised) or a repolarisation that did not happen
/// within the run (depolarised to the end).
struct DepolarisationIntervals {
  std::vector<double> activation_ms;      ///< #N
  std::vector<double> repolarisation_ms;  ///< #N
  std::string source;  ///< "aliev-panfilov" or "eikonal + APD <apd> ms", for the summary

  /// 1 if node i is depolarised at t, else 0.
  double depolarised(std::size_t i, double t_ms) const {
    const double a = activation_ms[i], r = repolarisation_ms[i];
    return a >= 0 && t_ms >= a && (r < 0 || t_ms < r) ? 1.0 : 0.0;
  }
};

/// Intervals from eikonal activation times (#N, ms, -1 unreached) and a fixed APD (ms, > 0).
DepolarisationIntervals intervals_from_activation(const std::vector<double>& activation_ms,
                                                  double apd_ms);

/// Per-tet active stress state of the seed's law.
class Contraction {
 public:
  /// Throws InputError (source, field "sigma0_kPa", "k_atp_per_ms", "k_rs_per_ms",
  /// "tet_scale[t]", "activation_ms") for impossible parameters or sizes.
  Contraction(const TetMesh& mesh, const ContractionParams& params,
              const DepolarisationIntervals& intervals, const std::string& source = "scene");

  /// Advances sigma_c from t_ms to t_ms + dt_ms with the control u evaluated at the step's
  /// midpoint (exact for a control constant over the step).
  void advance(double t_ms, double dt_ms);
  const std::vector<double>& sigma_kPa() const { return sigma_; }
  /// Restores a state (a checkpoint); #M values in [0, sigma0 scale].
  void set_sigma(const std::vector<double>& sigma_kPa);
  /// The control u of tet t at time t_ms (1/ms).
  double control(std::size_t t, double t_ms) const;
  const ContractionParams& params() const { return p_; }

 private:
  const TetMesh* mesh_;
  ContractionParams p_;
  DepolarisationIntervals iv_;
  std::vector<double> sigma_;
};

}  // namespace proheart
