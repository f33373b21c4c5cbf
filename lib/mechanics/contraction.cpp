#include "mechanics/contraction.h"

#include <cmath>

#include "core/error.h"

namespace proheart {

DepolarisationIntervals intervals_from_activation(const std::vector<double>& activation_ms,
                                                  double apd_ms) {
  PROHEART_REQUIRE(std::isfinite(apd_ms) && apd_ms > 0, "scene", "apd_ms", "must be > 0, got " << apd_ms);
  DepolarisationIntervals iv;
  iv.activation_ms = activation_ms;
  iv.repolarisation_ms.resize(activation_ms.size());
  for (std::size_t i = 0; i < activation_ms.size(); ++i)
    iv.repolarisation_ms[i] = activation_ms[i] >= 0 ? activation_ms[i] + apd_ms : -1.0;
  std::ostringstream os;
  os << "eikonal + APD " << apd_ms << " ms";
  iv.source = os.str();
  return iv;
}

Contraction::Contraction(const TetMesh& mesh, const ContractionParams& params,
                         const DepolarisationIntervals& intervals, const std::string& source)
    : mesh_(&mesh), p_(params), iv_(intervals) {
  PROHEART_REQUIRE(std::isfinite(p_.sigma0_kPa) && p_.sigma0_kPa >= 0, source, "sigma0_kPa",
                   "must be >= 0 kPa, got " << p_.sigma0_kPa);
  PROHEART_REQUIRE(std::isfinite(p_.k_atp_per_ms) && p_.k_atp_per_ms > 0, source, "k_atp_per_ms",
                   "must be > 0 (1/ms), got " << p_.k_atp_per_ms);
  PROHEART_REQUIRE(std::isfinite(p_.k_rs_per_ms) && p_.k_rs_per_ms > 0, source, "k_rs_per_ms",
                   "must be > 0 (1/ms), got " << p_.k_rs_per_ms);
  const auto m = static_cast<std::size_t>(mesh.tet_count());
  PROHEART_REQUIRE(p_.tet_scale.empty() || p_.tet_scale.size() == m, source, "tet_scale",
                   "expected " << m << " values, got " << p_.tet_scale.size());
  for (std::size_t t = 0; t < p_.tet_scale.size(); ++t)
    PROHEART_REQUIRE(std::isfinite(p_.tet_scale[t]) && p_.tet_scale[t] >= 0, source,
                     "tet_scale[" + std::to_string(t) + "]", "must be >= 0, got " << p_.tet_scale[t]);
  const auto n = static_cast<std::size_t>(mesh.point_count());
  PROHEART_REQUIRE(iv_.activation_ms.size() == n && iv_.repolarisation_ms.size() == n, source,
                   "activation_ms", "expected " << n << " activation and repolarisation times, got "
                                                << iv_.activation_ms.size() << " and "
                                                << iv_.repolarisation_ms.size());
  sigma_.assign(m, 0.0);
}

double Contraction::control(std::size_t t, double t_ms) const {
  double phi = 0;
  for (int a = 0; a < 4; ++a)
    phi += iv_.depolarised(static_cast<std::size_t>(mesh_->tets(static_cast<Eigen::Index>(t), a)), t_ms);
  phi *= 0.25;
  return phi * p_.k_atp_per_ms - (1.0 - phi) * p_.k_rs_per_ms;
}

void Contraction::advance(double t_ms, double dt_ms) {
  const double tm = t_ms + 0.5 * dt_ms;
  for (std::size_t t = 0; t < sigma_.size(); ++t) {
    const double u = control(t, tm);
    const double s0 = p_.sigma0_kPa * (p_.tet_scale.empty() ? 1.0 : p_.tet_scale[t]);
    const double target = u > 0 ? s0 : 0.0;
    sigma_[t] = target + (sigma_[t] - target) * std::exp(-std::abs(u) * dt_ms);
  }
}

void Contraction::set_sigma(const std::vector<double>& sigma_kPa) {
  PROHEART_REQUIRE(sigma_kPa.size() == sigma_.size(), "checkpoint", "sigma_c",
                   "expected " << sigma_.size() << " values, got " << sigma_kPa.size());
  sigma_ = sigma_kPa;
}

}  // namespace proheart
