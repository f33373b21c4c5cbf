#pragma once
// The phantom's ground truth as JSON, and its surfaces written as mesh files, for make-phantom
// and for tests and benchmarks of later stages.

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "image/image3.h"
#include "phantom/phantom.h"
#include "phantom/phantom_surfaces.h"

namespace proheart {

/// Ground truth for frames at `times_ms`: units and conventions, labels, all parameters, the
/// axis/apex/base geometry (world mm), per frame time, activation, LV/RV cavity volumes (mL),
/// myocardial volume, rotations (deg, CCW seen from the apex positive) at the base, equator and
/// apex levels, endocardial apex and base centre; summary EDV/ESV/EF (analytic, at the true ES
/// time, and over the frames), ED and ES frames (ES frame = the frame of smallest LV volume).
nlohmann::json phantom_truth_json(const Phantom& ph, const std::vector<double>& times_ms);

/// The phantom's exact displacement u(X, t) = forward(X, t) - X of the points `X` (#N by 3, world
/// mm) at each of `times_ms`: the motion of a model's nodes (make-phantom --motion-of).
std::vector<Points> phantom_displacements(const Phantom& ph, const Points& X, const std::vector<double>& times_ms);

/// The atlas part of truth.json for a zone image: zone names and voxel volumes (mL) of zones
/// 1..kAtlasZoneCount.
nlohmann::json atlas_zone_truth_json(const Labels3& zones);

/// Writes lv_endo, rv_endo, epi, base (myocardium-outward) and the closed cavities lv_cavity,
/// rv_cavity at time t to `dir/<prefix>_<name>.obj`; returns {name: file name}.
nlohmann::json write_phantom_surfaces(const Phantom& ph, double t_ms, const std::filesystem::path& dir,
                                      const std::string& prefix, const PhantomMeshParams& params = {});

}  // namespace proheart
