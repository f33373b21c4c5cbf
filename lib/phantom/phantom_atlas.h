#pragma once
// A synthetic myocardium atlas made of the phantom: a zone label image with the seven zones of
// the seed's atlas (Sermesant's Fig. 3, from the Visible Human myocardium atlas), and a fibre
// vector image from a known helix law. It is the truth that atlas labelling and fibre mapping
// (lib/anatomy/atlas.h) are tested against, and the atlas of sample_data/atlas.
//
// ZONES, at ED, of the myocardium only (0 elsewhere), in the phantom's local frame (phantom.h):
// the wall is split at mid height z_mid = (h + z_apex) / 2 between the base plane and the
// epicardial apex into a basal and an apical part.
//   RV free wall (outside the LV epicardium)  basal: 4 basal RV         apical: 6 apical RV
//   LV wall facing the RV cavity (septum)     basal: 2 basal septum     apical: 7
//   LV free wall, inner half of the wall      basal: 1 basal LV endo    apical: 7
//   LV free wall, outer half, posterior       basal: 3 dorsobasal LV epi apical: 7
//   LV free wall, outer half, anterior        basal: 5 basal LV epi     apical: 7
// (7 = apical LV epicardial: the seed's atlas has one apical LV zone.) The septum is the LV wall
// whose ray from the long axis meets the RV cavity; posterior is local y < 0 (anterior = +y:
// seen from the apex with anterior up, the RV is on the left). The inner/outer half is the
// transmural depth s < 1/2, s defined below.
//
// FIBRES: f = cos(alpha) e_c + sin(alpha) e_l with alpha = alpha_endo + s (alpha_epi -
// alpha_endo), where s in [0, 1] is the transmural depth: the point lies on the spheroid of
// semi-axes (a + s (A - a), c + s (C - c)) in the LV wall, on the ellipsoid of semi-axes
// (Ax + s w, Ay + s w, Cr + s w) in the RV free wall (w = rv_wall_mm). n is that surface's unit
// outward normal, e_c = normalise(e_z x n) (circumferential) and e_l = n x e_c (toward the base)
// — the frame of lib/anatomy's LDRB fibres. Near the long axis (apex) e_c is undefined; there
// e_c = e_y is used. The field is a smooth function of the point away from the apex and the
// LV-RV junction; the vector image stores it in world coordinates at voxel centres.

#include <cstdint>
#include <string>

#include "image/image3.h"
#include "phantom/phantom.h"

namespace proheart {

/// The seed's atlas zones (values of the zone image).
enum AtlasZone : std::int32_t {
  kZoneNone = 0,
  kZoneBasalLvEndo = 1,
  kZoneBasalSeptum = 2,
  kZoneDorsobasalLvEpi = 3,
  kZoneBasalRv = 4,
  kZoneBasalLvEpi = 5,
  kZoneApicalRv = 6,
  kZoneApicalLvEpi = 7,
};
inline constexpr int kAtlasZoneCount = 7;

/// "basal_lv_endo", ..., "apical_lv_epi"; "none" for 0; "zone_N" for other values.
std::string atlas_zone_name(int zone);

/// Transmural depth s in [0, 1] of an ED myocardium point (LOCAL mm) and the unit normal n of
/// its level surface (local). `rv_wall` says which wall the point is in.
double phantom_transmural_depth(const Phantom& ph, const Vec3& X_local, bool rv_wall, Vec3* normal = nullptr);

/// Zone of an ED point (world mm): 1..7 in the myocardium, 0 elsewhere.
std::int32_t phantom_atlas_zone(const Phantom& ph, const Vec3& X_world);

/// Unit fibre direction (world) at an ED myocardium point (world mm); zero outside the myocardium.
Vec3 phantom_fibre(const Phantom& ph, const Vec3& X_world, double alpha_endo_deg = 60, double alpha_epi_deg = -60);

/// The zone image at voxel centres.
Labels3 render_phantom_atlas_zones(const Phantom& ph, const ImageGeometry& geometry);

/// The fibre vector image at voxel centres (zero vectors outside the myocardium).
VectorImage3 render_phantom_fibres(const Phantom& ph, const ImageGeometry& geometry, double alpha_endo_deg = 60,
                                   double alpha_epi_deg = -60);

}  // namespace proheart
