#include "phantom/phantom_atlas.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace proheart {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// Root in [0, 1] of a function decreasing in s (clamped to the ends when it has none there).
template <class F>
double decreasing_root(F f) {
  if (f(0.0) <= 0) return 0;
  if (f(1.0) >= 0) return 1;
  double lo = 0, hi = 1;
  for (int i = 0; i < 60; ++i) {
    const double m = 0.5 * (lo + hi);
    (f(m) > 0 ? lo : hi) = m;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

std::string atlas_zone_name(int zone) {
  static const std::array<const char*, 8> names = {"none",         "basal_lv_endo", "basal_septum",
                                                   "dorsobasal_lv_epi", "basal_rv", "basal_lv_epi",
                                                   "apical_rv",    "apical_lv_epi"};
  if (zone >= 0 && zone <= kAtlasZoneCount) return names[static_cast<std::size_t>(zone)];
  return "zone_" + std::to_string(zone);
}

double phantom_transmural_depth(const Phantom& ph, const Vec3& X, bool rv_wall, Vec3* normal) {
  const PhantomParams& p = ph.params();
  if (!rv_wall) {
    const double a = p.lv_endo_radius_mm, c = p.lv_endo_half_length_mm;
    const double da = p.lv_wall_mm, dc = p.lv_apex_wall_mm;
    const double q = X.x() * X.x() + X.y() * X.y(), z2 = X.z() * X.z();
    const double s = decreasing_root([&](double t) {
      const double as = a + t * da, cs = c + t * dc;
      return q / (as * as) + z2 / (cs * cs) - 1;
    });
    if (normal) {
      const double as = a + s * da, cs = c + s * dc;
      *normal = Vec3(X.x() / (as * as), X.y() / (as * as), X.z() / (cs * cs)).normalized();
    }
    return s;
  }
  const double w = p.rv_wall_mm;
  const Vec3 d(X.x() - p.rv_center_x_mm, X.y(), X.z() - p.rv_center_z_mm);
  const Vec3 r0(p.rv_radius_x_mm, p.rv_radius_y_mm, p.rv_half_length_mm);
  const double s = decreasing_root([&](double t) {
    return (d.array() / (r0.array() + t * w)).square().sum() - 1;
  });
  if (normal) *normal = (d.array() / (r0.array() + s * w).square()).matrix().normalized();
  return s;
}

std::int32_t phantom_atlas_zone(const Phantom& ph, const Vec3& X_world) {
  const Vec3 X = ph.to_local(X_world);
  bool rv_wall = false;
  if (ph.label_ed_local(X, &rv_wall) != kPhantomMyocardium) return kZoneNone;
  const double z_mid = 0.5 * (ph.base_level_mm() + ph.apex_level_mm());
  const bool basal = X.z() > z_mid;
  if (rv_wall) return basal ? kZoneBasalRv : kZoneApicalRv;
  if (!basal) return kZoneApicalLvEpi;
  if (ph.ray(std::atan2(X.y(), X.x()), X.z()).rv_cavity) return kZoneBasalSeptum;
  if (phantom_transmural_depth(ph, X, false) < 0.5) return kZoneBasalLvEndo;
  return X.y() < 0 ? kZoneDorsobasalLvEpi : kZoneBasalLvEpi;
}

Vec3 phantom_fibre(const Phantom& ph, const Vec3& X_world, double alpha_endo_deg, double alpha_epi_deg) {
  const Vec3 X = ph.to_local(X_world);
  bool rv_wall = false;
  if (ph.label_ed_local(X, &rv_wall) != kPhantomMyocardium) return Vec3::Zero();
  Vec3 n;
  const double s = phantom_transmural_depth(ph, X, rv_wall, &n);
  Vec3 ec = Vec3::UnitZ().cross(n);
  ec = ec.norm() > 1e-6 ? ec.normalized() : Vec3::UnitY();
  const Vec3 el = n.cross(ec).normalized();
  const double alpha = (alpha_endo_deg + s * (alpha_epi_deg - alpha_endo_deg)) * kDegToRad;
  return ph.rotation() * (std::cos(alpha) * ec + std::sin(alpha) * el).normalized();
}

Labels3 render_phantom_atlas_zones(const Phantom& ph, const ImageGeometry& geometry) {
  Labels3 out(geometry, kZoneNone);
  for (int k = 0; k < out.nz(); ++k)
    for (int j = 0; j < out.ny(); ++j)
      for (int i = 0; i < out.nx(); ++i)
        out(i, j, k) = phantom_atlas_zone(ph, geometry.index_to_world(Vec3(i, j, k)));
  return out;
}

VectorImage3 render_phantom_fibres(const Phantom& ph, const ImageGeometry& geometry, double alpha_endo_deg,
                                   double alpha_epi_deg) {
  VectorImage3 out(geometry, Eigen::Vector3f::Zero());
  for (int k = 0; k < out.nz(); ++k)
    for (int j = 0; j < out.ny(); ++j)
      for (int i = 0; i < out.nx(); ++i)
        out(i, j, k) = phantom_fibre(ph, geometry.index_to_world(Vec3(i, j, k)), alpha_endo_deg, alpha_epi_deg)
                           .cast<float>();
  return out;
}

}  // namespace proheart
