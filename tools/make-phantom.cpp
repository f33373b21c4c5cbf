// make-phantom: renders the analytic moving biventricular phantom (lib/phantom) to images, with
// its ground truth (truth.json) and exact surfaces beside them.
//
// Outputs in --out DIR:
//   labels.nii.gz        label image (0 background, 1 myocardium, 2 LV blood, 3 RV blood):
//                        3D with --static, else 4D (one volume per frame, int32 frames as float)
//   image.nii.gz         intensity image (mri or spect), 3D or 4D; not written for --modality labels
//   truth.json           per-frame times, LV/RV volumes, EF, ED/ES frames, rotations, geometry,
//                        all phantom parameters, the effective options, and the surface files
//   surfaces/frame_NNN_{lv_endo,rv_endo,epi,base,lv_cavity,rv_cavity}.obj
//   atlas_zones.nii.gz   with --atlas: the synthetic atlas at ED (lib/phantom/phantom_atlas.h),
//                        the seed's seven myocardium zones (uint8, 0 outside the myocardium)
//   atlas_fibres.nii.gz  with --atlas: the known fibre field (helix +60 deg endo to -60 deg epi),
//                        a 3-component NIfTI (world RAS components, zero outside the myocardium)
//   series.h5 + .xdmf    with --motion-of MODEL.h5: the phantom's exact motion applied to the
//                        nodes of a heart model meshed from its ED frame, at the truth's frame
//                        times (the exact input of heart-report; truth.json is its truth)
//
// Sample runs:
//   make-phantom -o ph --static --spacing 3 3 3
//   make-phantom -o cine --modality mri --spacing 3 3 8 --frames 6 --snr 25 --seed 3 --no-surfaces
//   make-phantom -o spect --modality spect --spacing 4.5 4.5 4.5 --frames 4 --no-surfaces
//   make-phantom -o es --params sample_data/scenes/phantom_params.json --static --time 370 --no-surfaces
//   mesh-from-image sample_data/static/labels.nii.gz --labels 1 --decimate-faces 3000 --cell-size 6
//       --facet-size 6 --facet-distance 1 -o m                        (a coarse heart, ~7k tets)
//   make-phantom -o motion --modality labels --frames 6 --spacing 3 3 3 --no-surfaces --motion-of m/heart.h5
//   make-phantom -o atlas --modality labels --static --spacing 2 2 2 --atlas --no-surfaces
//
// Exit status 2 on bad input (unknown or impossible parameters, bad options).

#include <algorithm>
#include <cmath>

#include <filesystem>
#include <fstream>
#include <iostream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "core/output_set.h"
#include "image/image_io.h"
#include "io/heart_model_io.h"
#include "io/report.h"
#include "io/time_series.h"
#include "phantom/phantom.h"
#include "phantom/phantom_atlas.h"
#include "phantom/phantom_render.h"
#include "phantom/phantom_truth.h"
#include "cli.h"

namespace {
std::int16_t round_to_int16(float v) {
  return static_cast<std::int16_t>(std::clamp(std::lround(v), -32768L, 32767L));
}
proheart::Image3<std::int16_t> round_to_int16(const proheart::Image3<float>& img) {
  proheart::Image3<std::int16_t> out = img.like<std::int16_t>();
  for (std::size_t n = 0; n < img.size(); ++n) out[n] = round_to_int16(img[n]);
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace proheart;
  cli::Tool tool{"make-phantom", "Render the analytic moving biventricular heart phantom with its ground truth"};
  std::string out_dir, params_file, modality_name = "mri";
  std::vector<double> spacing{1.5, 1.5, 1.5};
  int frames = 10, supersampling = 2, seed = 1;
  bool is_static = false, no_surfaces = false, int16 = false;
  double snr = -1, time_ms = 0, margin = 10, psf = -1, bias = -1, surface_edge = 1.5;
  tool.output(out_dir, "Output folder (created if missing)");
  tool.option("-p,--params", params_file, "Phantom parameter JSON (missing keys keep defaults)")
      ->check(CLI::ExistingFile);
  tool.option("-m,--modality", modality_name, "Intensity modality: mri, spect or labels")
      ->check(CLI::IsMember({"mri", "spect", "labels"}));
  tool.option("-s,--spacing", spacing, "Voxel spacing X Y Z (mm)")->expected(3);
  tool.option("-f,--frames", frames, "Number of frames over one cycle (4D)")->check(CLI::Range(1, 1000));
  tool.flag("--static", is_static, "One 3D frame at --time instead of a 4D sequence");
  tool.option("-t,--time", time_ms, "Time (ms) of the --static frame (0 = ED)");
  tool.option("--snr", snr, "Signal-to-noise ratio (reference intensity / noise sigma); 0 = no noise "
                               "(default: 20 mri, 10 spect)");
  tool.option("--seed", seed, "Noise seed (deterministic)");
  tool.option("--supersampling", supersampling, "Sub-samples per voxel axis (partial volume)")
      ->check(CLI::Range(1, 8));
  tool.option("--psf", psf, "Point-spread Gaussian sigma (mm) (default: 0.7 mri, 5 spect)");
  tool.option("--bias", bias, "Bias field amplitude (default: 0.1 mri, 0 spect)");
  tool.option("--margin", margin, "Margin (mm) around the ED heart");
  tool.option("--surface-edge", surface_edge, "Edge length (mm) of the truth surface meshes");
  tool.flag("--no-surfaces", no_surfaces, "Do not write the truth surfaces");
  std::string motion_of;
  tool.option("--motion-of", motion_of,
                 "Heart model (.h5) meshed from the ED frame: write series.h5 with the phantom's exact "
                 "motion of its nodes")
      ->check(CLI::ExistingFile);
  bool atlas = false;
  double atlas_alpha_endo = 60, atlas_alpha_epi = -60;
  tool.flag("--atlas", atlas, "Also write the synthetic atlas at ED: atlas_zones.nii.gz and atlas_fibres.nii.gz");
  tool.option("--atlas-alpha-endo", atlas_alpha_endo, "Helix angle of the atlas fibres at the endocardium (degrees)");
  tool.option("--atlas-alpha-epi", atlas_alpha_epi, "Helix angle of the atlas fibres at the epicardium (degrees)");
  tool.flag("--int16", int16, "Round intensities to integers: int16 voxels for --static, "
                                 "integer-valued float32 for 4D (smaller files)");

  return tool.run(argc, argv, [&] {
    namespace fs = std::filesystem;
    // 1. Parameters.
    const PhantomParams params = params_file.empty() ? PhantomParams{} : read_phantom_params(params_file);
    const Phantom ph(params, params_file);
    PhantomRenderParams rp = default_render_params(parse_phantom_modality(modality_name));
    if (snr >= 0) rp.snr = snr;
    if (psf >= 0) rp.psf_sigma_mm = psf;
    if (bias >= 0) rp.bias_amplitude = bias;
    rp.seed = static_cast<std::uint64_t>(seed);
    if (rp.modality != PhantomModality::labels) rp.supersampling = supersampling;
    validate_render_params(rp);
    PROHEART_REQUIRE(surface_edge > 0, "", "--surface-edge", "must be > 0 mm");
    for (auto [opt, v] : {std::pair{"--atlas-alpha-endo", atlas_alpha_endo}, {"--atlas-alpha-epi", atlas_alpha_epi}})
      PROHEART_REQUIRE(std::abs(v) <= 90, "", opt, "must be within [-90, 90] degrees, got " << v);
    const Vec3 sp(spacing[0], spacing[1], spacing[2]);
    const ImageGeometry geom = phantom_default_geometry(ph, sp, margin);
    const std::vector<double> times = is_static ? std::vector<double>{time_ms} : phantom_cycle_times(ph, frames);
    nlohmann::json options = {{"params", params_file},       {"modality", modality_name},
                              {"spacing_mm", spacing},       {"frames", times.size()},
                              {"static", is_static},         {"time_ms", time_ms},
                              {"snr", rp.snr},               {"seed", seed},
                              {"supersampling", rp.supersampling}, {"psf_sigma_mm", rp.psf_sigma_mm},
                              {"bias_amplitude", rp.bias_amplitude}, {"margin_mm", margin},
                              {"surface_edge_mm", surface_edge}, {"int16", int16}};
    NiftiWriteOptions how_made;
    how_made.comment = tool.record().dump();
    const fs::path out(out_dir);
    if (!params_file.empty()) {
      require_not_an_input(out / "truth.json", {params_file});
    }
    // Before anything is written: the model of --motion-of (X.h5 or X.xdmf) is an input.
    if (!motion_of.empty()) require_not_an_input(out / "series.h5", {motion_of});
    // The outputs are one set (core/output_set.h): staged, renamed into place with truth.json
    // (listing them) last.
    OutputSet set(out, "truth.json");

    // 2. Images.
    const fs::path labels_path = set.staged("labels.nii.gz"), image_path = set.staged("image.nii.gz");
    Stopwatch sw;
    if (is_static) {
      write_image(render_phantom_labels(ph, geom, time_ms), labels_path, how_made);
      if (rp.modality != PhantomModality::labels) {
        const Image3<float> img = render_phantom_image(ph, geom, time_ms, rp);
        if (int16) write_image(round_to_int16(img), image_path, how_made);
        else write_image(img, image_path, how_made);
      }
    } else {
      Sequence4 lab;
      lab.times_ms = times;
      for (double t : times) {
        const Labels3 l = render_phantom_labels(ph, geom, t);
        Image3<float> f(geom, 0.0f);
        for (std::size_t n = 0; n < l.size(); ++n) f[n] = static_cast<float>(l[n]);
        lab.frames.push_back(std::move(f));
      }
      write_sequence(lab, labels_path, how_made);
      if (rp.modality != PhantomModality::labels) {
        Sequence4 seq = render_phantom_sequence(ph, geom, times, rp);
        if (int16)
          for (auto& f : seq.frames)
            for (auto& v : f.voxels()) v = static_cast<float>(round_to_int16(v));
        write_sequence(seq, image_path, how_made);
      }
    }
    const double render_ms = sw.elapsed_ms();

    // 3. Truth and surfaces.
    nlohmann::json truth = phantom_truth_json(ph, times);
    truth["options"] = options;
    truth["made_by"] = tool.record();
    truth["images"] = {{"labels", "labels.nii.gz"},
                       {"image", rp.modality == PhantomModality::labels ? "" : "image.nii.gz"},
                       {"dims", {geom.dims.x(), geom.dims.y(), geom.dims.z()}},
                       {"spacing_mm", spacing},
                       {"render", {{"modality", modality_name},
                                   {"intensities", {{"background", rp.background},
                                                    {"lv_myocardium", rp.lv_myocardium},
                                                    {"rv_myocardium", rp.rv_myocardium},
                                                    {"lv_blood", rp.lv_blood},
                                                    {"rv_blood", rp.rv_blood}}},
                                   {"noise", rp.snr > 0 ? (rp.rician ? "rician" : "gaussian") : "none"}}}};
    if (!no_surfaces) {
      PhantomMeshParams mp;
      mp.edge_mm = surface_edge;
      for (std::size_t k = 0; k < times.size(); ++k) {
        char prefix[32];
        std::snprintf(prefix, sizeof prefix, "frame_%03zu", k);
        nlohmann::json files = write_phantom_surfaces(ph, times[k], set.staged("surfaces/x").parent_path(), prefix, mp);
        for (auto& [name, f] : files.items()) f = "surfaces/" + f.get<std::string>();
        truth["frames"][k]["surfaces"] = files;
      }
    }
    // 4. Atlas at ED.
    if (atlas) {
      const Labels3 zones = render_phantom_atlas_zones(ph, geom);
      Image3<std::uint8_t> z8 = zones.like<std::uint8_t>(0);
      for (std::size_t n = 0; n < zones.size(); ++n) z8[n] = static_cast<std::uint8_t>(zones[n]);
      write_image(z8, set.staged("atlas_zones.nii.gz"), how_made);
      write_vector_image(render_phantom_fibres(ph, geom, atlas_alpha_endo, atlas_alpha_epi), set.staged("atlas_fibres.nii.gz"));
      truth["atlas"] = atlas_zone_truth_json(zones);
      truth["atlas"].update({{"zones", "atlas_zones.nii.gz"},
                        {"fibres", "atlas_fibres.nii.gz"},
                        {"fibre_alpha_endo_deg", atlas_alpha_endo},
                        {"fibre_alpha_epi_deg", atlas_alpha_epi},
                        {"time_ms", 0}});
    }
    // 5. Exact motion of a model's nodes.
    if (!motion_of.empty()) {
      require_not_an_input(out / "series.h5", {motion_of});
      const HeartModel model = read_heart_model(motion_of);
      TimeSeries series;
      series.mesh = model.mesh;
      series.times_ms = times;
      series.displacement = phantom_displacements(ph, model.mesh.points, times);
      series.metadata = {{"source", "make-phantom exact motion"}, {"model", motion_of}, {"truth", "truth.json"},
                         {"made_by", tool.record()}};
      write_time_series(series, set.staged("series.h5"));
      truth["series"] = "series.h5";
    }
    write_json_file(truth, set.staged("truth.json"));
    set.commit();
    // 6. Summary.
    const auto& s = truth["summary"];
    std::cout << "make-phantom: " << (is_static ? "static" : std::to_string(times.size()) + " frames") << " "
              << modality_name << " " << geom.dims.x() << "x" << geom.dims.y() << "x" << geom.dims.z() << " @ "
              << spacing[0] << "x" << spacing[1] << "x" << spacing[2] << " mm; LV EDV "
              << s["lv_edv_ml"].get<double>() << " mL ESV " << s["lv_esv_ml"].get<double>() << " mL EF "
              << s["lv_ef"].get<double>() << "; RV EDV " << s["rv_edv_ml"].get<double>() << " mL EF "
              << s["rv_ef"].get<double>() << "; wrote " << (out / "labels.nii.gz").string()
              << (rp.modality == PhantomModality::labels ? "" : ", " + (out / "image.nii.gz").string()) << ", "
              << (out / "truth.json").string() << (no_surfaces ? "" : ", surfaces/")
              << (atlas ? ", atlas_zones.nii.gz, atlas_fibres.nii.gz" : "") << " (render "
              << static_cast<int>(render_ms) << " ms)\n";
    return 0;
  });
}
