#pragma once
// Rendering the phantom to images on any grid (anisotropic and oblique voxels allowed): label
// images, and intensity images that imitate cine MRI or SPECT, with partial volume, blur, a
// smooth bias field and noise at a given SNR.
//
// Pipeline of render_phantom_image, in this order:
//   1. partial volume: each voxel is the mean of the class intensities at n^3 sub-samples
//      (offsets (s + 0.5)/n - 0.5 voxel along each index axis). Voxels whose centre class equals
//      that of all 26 neighbours' centres are filled without sub-sampling (early out; a structure
//      thinner than a voxel that misses every voxel centre can be missed: set early_out = false
//      for an exact partial volume).
//   2. blur: lib/image's separable gaussian_smooth with psf_sigma_mm (mm, world, the same in
//      every direction; kernel cut at 4 sigma, border clamped).
//   3. bias: multiplicative exp(bias_amplitude * b(x)), b a sum of three cosines of wavelength
//      bias_wavelength_mm along the world axes with phases drawn from `seed` (|b| <= 1).
//   4. noise: sigma = reference / snr, reference = the largest class intensity (blood for MRI,
//      myocardium for SPECT). Rician (magnitude of a complex Gaussian) or Gaussian. Drawn
//      sequentially from a std::mt19937_64 seeded with (seed, frame index): deterministic.

#include <cstdint>
#include <string>
#include <vector>

#include "image/image3.h"
#include "phantom/phantom.h"

namespace proheart {

enum class PhantomModality { labels, mri, spect };

/// "labels", "mri", "spect" (InputError otherwise, field "modality").
PhantomModality parse_phantom_modality(const std::string& s);
std::string to_string(PhantomModality m);

struct PhantomRenderParams {
  PhantomModality modality = PhantomModality::mri;
  int supersampling = 2;            ///< n: n^3 sub-samples per voxel, 1..8
  bool early_out = true;
  double psf_sigma_mm = 0.7;        ///< Gaussian point-spread sigma (mm), 0 = none
  double snr = 20;                  ///< reference / noise sigma; 0 = no noise
  bool rician = true;               ///< Rician (MRI magnitude) or Gaussian noise
  std::uint64_t seed = 1;
  double bias_amplitude = 0.1;      ///< 0 = no bias field
  double bias_wavelength_mm = 400;
  // Class intensities (arbitrary units).
  double background = 15, lv_myocardium = 60, rv_myocardium = 60, lv_blood = 200, rv_blood = 190;
};

/// Defaults for a modality: MRI (bright blood, mid-grey myocardium, dark background, psf 0.7 mm,
/// SNR 20 Rician, bias 0.1) or SPECT (myocardium bright, RV wall faint, blood dark, psf 5 mm,
/// SNR 10 Gaussian, no bias). For labels the intensities are the label values and nothing else
/// is applied.
PhantomRenderParams default_render_params(PhantomModality m);
/// InputError unless the parameters are usable (named field).
void validate_render_params(const PhantomRenderParams& p);

/// Axis-aligned grid with the given spacing (mm) covering the ED heart plus `margin_mm`.
ImageGeometry phantom_default_geometry(const Phantom& ph, const Vec3& spacing_mm, double margin_mm = 10);

/// Label image at time t: the label at each voxel centre (kPhantom* values).
Labels3 render_phantom_labels(const Phantom& ph, const ImageGeometry& geometry, double t_ms);

/// Intensity image at time t; `frame` seeds the noise (with params.seed) so frames differ.
Image3<float> render_phantom_image(const Phantom& ph, const ImageGeometry& geometry, double t_ms,
                                   const PhantomRenderParams& params, int frame = 0);

/// Frames at `times_ms` (ms, increasing), frame k rendered with frame index k.
Sequence4 render_phantom_sequence(const Phantom& ph, const ImageGeometry& geometry,
                                  const std::vector<double>& times_ms, const PhantomRenderParams& params);

/// The frame times of N frames over one cycle: t_k = k * period / N (ms).
std::vector<double> phantom_cycle_times(const Phantom& ph, int frames);

}  // namespace proheart
