// Rendering the phantom to label and intensity images.

#include "phantom/phantom_render.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <thread>

#include "core/error.h"
#include "image/filters.h"
#include "phantom/phantom_surfaces.h"

namespace proheart {

namespace {

// Classes used while rendering (finer than labels: the RV free wall is its own class).
enum Class : std::uint8_t { kBg = 0, kLvMyo = 1, kLvBlood = 2, kRvBlood = 3, kRvMyo = 4 };

std::uint8_t class_at(const Phantom& ph, const Vec3& x_world, double t) {
  bool rv_wall = false;
  const std::int32_t l = ph.label_ed_local(ph.inverse_local(ph.to_local(x_world), t), &rv_wall);
  if (l == kPhantomMyocardium) return rv_wall ? kRvMyo : kLvMyo;
  return static_cast<std::uint8_t>(l);
}

std::int32_t label_of(std::uint8_t c) { return c == kRvMyo ? kPhantomMyocardium : c; }

// Runs body(k) for every slice k on up to hardware_concurrency threads.
template <class Body>
void parallel_slices(int nz, Body&& body) {
  const int nt = std::max(1, std::min<int>(static_cast<int>(std::thread::hardware_concurrency()), nz));
  std::vector<std::thread> pool;
  for (int w = 0; w < nt; ++w)
    pool.emplace_back([&, w] {
      for (int k = w; k < nz; k += nt) body(k);
    });
  for (auto& th : pool) th.join();
}

// Class of every voxel centre.
Image3<std::uint8_t> centre_classes(const Phantom& ph, const ImageGeometry& g, double t) {
  Image3<std::uint8_t> cls(g, 0);
  parallel_slices(g.dims.z(), [&](int k) {
    for (int j = 0; j < g.dims.y(); ++j)
      for (int i = 0; i < g.dims.x(); ++i)
        cls(i, j, k) = class_at(ph, g.index_to_world(Vec3(i, j, k)), t);
  });
  return cls;
}

void check_geometry(const ImageGeometry& g) {
  PROHEART_REQUIRE((g.dims.array() > 0).all(), "", "geometry",
                   "image dims must be positive, got " << g.dims.transpose());
  PROHEART_REQUIRE(std::abs(g.affine.block<3, 3>(0, 0).determinant()) > 1e-12, "", "geometry",
                   "the image affine is singular");
}

}  // namespace

PhantomModality parse_phantom_modality(const std::string& s) {
  if (s == "labels") return PhantomModality::labels;
  if (s == "mri") return PhantomModality::mri;
  if (s == "spect") return PhantomModality::spect;
  throw InputError("", "modality", "expected labels, mri or spect, got '" + s + "'");
}

std::string to_string(PhantomModality m) {
  switch (m) {
    case PhantomModality::labels: return "labels";
    case PhantomModality::mri: return "mri";
    case PhantomModality::spect: return "spect";
  }
  return "?";
}

PhantomRenderParams default_render_params(PhantomModality m) {
  PhantomRenderParams p;
  p.modality = m;
  if (m == PhantomModality::spect) {
    p.psf_sigma_mm = 5;
    p.snr = 10;
    p.rician = false;
    p.bias_amplitude = 0;
    p.background = 8;
    p.lv_myocardium = 100;
    p.rv_myocardium = 35;
    p.lv_blood = 15;
    p.rv_blood = 12;
  } else if (m == PhantomModality::labels) {
    p.psf_sigma_mm = 0;
    p.snr = 0;
    p.bias_amplitude = 0;
    p.supersampling = 1;
    p.background = kPhantomBackground;
    p.lv_myocardium = p.rv_myocardium = kPhantomMyocardium;
    p.lv_blood = kPhantomLVBlood;
    p.rv_blood = kPhantomRVBlood;
  }
  return p;
}

void validate_render_params(const PhantomRenderParams& p) {
  PROHEART_REQUIRE(p.supersampling >= 1 && p.supersampling <= 8, "", "supersampling",
                   "must be in 1..8, got " << p.supersampling);
  PROHEART_REQUIRE(p.psf_sigma_mm >= 0 && std::isfinite(p.psf_sigma_mm), "", "psf_sigma_mm",
                   "must be >= 0, got " << p.psf_sigma_mm);
  PROHEART_REQUIRE(p.snr >= 0 && std::isfinite(p.snr), "", "snr", "must be >= 0 (0 = no noise), got " << p.snr);
  PROHEART_REQUIRE(std::isfinite(p.bias_amplitude) && std::abs(p.bias_amplitude) <= 2, "", "bias_amplitude",
                   "must be within [-2, 2], got " << p.bias_amplitude);
  PROHEART_REQUIRE(p.bias_wavelength_mm > 0, "", "bias_wavelength_mm", "must be > 0, got " << p.bias_wavelength_mm);
}

ImageGeometry phantom_default_geometry(const Phantom& ph, const Vec3& spacing, double margin) {
  PROHEART_REQUIRE((spacing.array() > 0).all() && spacing.allFinite(), "", "spacing",
                   "voxel spacing must be > 0 mm, got " << spacing.transpose());
  PROHEART_REQUIRE(margin >= 0, "", "margin", "must be >= 0 mm");
  PhantomMeshParams mp;
  mp.edge_mm = 2;
  const PhantomSurfaces s = phantom_surfaces(ph, 0, mp);
  BBox3 box = bounding_box(s.epi.V);
  box.lo.array() -= margin;
  box.hi.array() += margin;
  const Vec3 size = box.size();
  Vec3i dims;
  for (int d = 0; d < 3; ++d) dims[d] = std::max(1, static_cast<int>(std::ceil(size[d] / spacing[d])) + 1);
  // Centre the grid on the box.
  const Vec3 extent = (dims.cast<double>().array() - 1).matrix().cwiseProduct(spacing);
  return ImageGeometry::axis_aligned(dims, spacing, box.center() - 0.5 * extent);
}

std::vector<double> phantom_cycle_times(const Phantom& ph, int frames) {
  PROHEART_REQUIRE(frames >= 1, "", "frames", "must be >= 1, got " << frames);
  std::vector<double> t(static_cast<std::size_t>(frames));
  for (int k = 0; k < frames; ++k) t[static_cast<std::size_t>(k)] = ph.period_ms() * k / frames;
  return t;
}

Labels3 render_phantom_labels(const Phantom& ph, const ImageGeometry& g, double t) {
  check_geometry(g);
  const Image3<std::uint8_t> cls = centre_classes(ph, g, t);
  Labels3 out(g, 0);
  for (std::size_t n = 0; n < cls.size(); ++n) out[n] = label_of(cls[n]);
  return out;
}

Image3<float> render_phantom_image(const Phantom& ph, const ImageGeometry& g, double t,
                                   const PhantomRenderParams& p, int frame) {
  check_geometry(g);
  validate_render_params(p);
  const double value[5] = {p.background, p.lv_myocardium, p.lv_blood, p.rv_blood, p.rv_myocardium};
  const Image3<std::uint8_t> cls = centre_classes(ph, g, t);
  Image3<float> img(g, 0.0f);
  const int n = p.supersampling;
  const int nx = g.dims.x(), ny = g.dims.y(), nz = g.dims.z();
  parallel_slices(nz, [&](int k) {
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::uint8_t c = cls(i, j, k);
        bool uniform = p.early_out || n == 1;
        if (p.early_out && n > 1) {
          for (int dk = -1; dk <= 1 && uniform; ++dk)
            for (int dj = -1; dj <= 1 && uniform; ++dj)
              for (int di = -1; di <= 1 && uniform; ++di) {
                const int a = std::clamp(i + di, 0, nx - 1), b = std::clamp(j + dj, 0, ny - 1),
                          e = std::clamp(k + dk, 0, nz - 1);
                if (cls(a, b, e) != c) uniform = false;
              }
        }
        if (uniform && n == 1) {
          img(i, j, k) = static_cast<float>(value[c]);
          continue;
        }
        if (uniform) {
          img(i, j, k) = static_cast<float>(value[c]);
          continue;
        }
        double sum = 0;
        for (int sk = 0; sk < n; ++sk)
          for (int sj = 0; sj < n; ++sj)
            for (int si = 0; si < n; ++si) {
              const Vec3 ijk(i + (si + 0.5) / n - 0.5, j + (sj + 0.5) / n - 0.5, k + (sk + 0.5) / n - 0.5);
              sum += value[class_at(ph, g.index_to_world(ijk), t)];
            }
        img(i, j, k) = static_cast<float>(sum / (n * n * n));
      }
  });
  if (p.modality == PhantomModality::labels) return img;
  if (p.psf_sigma_mm > 0) {
    GaussianParams gp;
    gp.sigma_mm = p.psf_sigma_mm;
    img = gaussian_smooth(img, gp);
  }
  std::mt19937_64 rng(p.seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(frame) + 1);
  if (p.bias_amplitude != 0) {
    // Phases depend on the seed only (not the frame): the coil does not move.
    std::mt19937_64 brng(p.seed ^ 0xB1A5B1A5ull);
    std::uniform_real_distribution<double> U(0, 2 * std::numbers::pi);
    const double ph0 = U(brng), ph1 = U(brng), ph2 = U(brng);
    const double kw = 2 * std::numbers::pi / p.bias_wavelength_mm;
    const Vec3 c = ph.center();
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const Vec3 x = g.index_to_world(Vec3(i, j, k)) - c;
          const double b = (std::cos(kw * x.x() + ph0) + std::cos(kw * x.y() + ph1) + std::cos(kw * x.z() + ph2)) / 3;
          img(i, j, k) = static_cast<float>(img(i, j, k) * std::exp(p.bias_amplitude * b));
        }
  }
  if (p.snr > 0) {
    const double ref = std::max({p.background, p.lv_myocardium, p.rv_myocardium, p.lv_blood, p.rv_blood});
    const double sigma = ref / p.snr;
    std::normal_distribution<double> N(0, sigma);
    for (std::size_t v = 0; v < img.size(); ++v) {
      const double s = img[v];
      if (p.rician) {
        const double re = s + N(rng), im = N(rng);
        img[v] = static_cast<float>(std::sqrt(re * re + im * im));
      } else {
        img[v] = static_cast<float>(s + N(rng));
      }
    }
  }
  return img;
}

Sequence4 render_phantom_sequence(const Phantom& ph, const ImageGeometry& g, const std::vector<double>& times,
                                  const PhantomRenderParams& p) {
  PROHEART_REQUIRE(!times.empty(), "", "frames", "at least one frame time is needed");
  for (std::size_t k = 1; k < times.size(); ++k)
    PROHEART_REQUIRE(times[k] > times[k - 1], "", "times_ms", "frame times must increase");
  Sequence4 seq;
  seq.times_ms = times;
  for (std::size_t k = 0; k < times.size(); ++k)
    seq.frames.push_back(render_phantom_image(ph, g, times[k], p, static_cast<int>(k)));
  return seq;
}

}  // namespace proheart
