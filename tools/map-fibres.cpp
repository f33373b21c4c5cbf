// map-fibres: assigns a fibre direction to every tet of a heart model, with the rule-based LDRB
// method (Bayer et al. 2012), or from a vector image (an atlas's fibres, a DTI eigenvector).
//   1. read the model (.h5)
//   2a. LDRB (default): needs the lv_endo and epi surfaces (label-mesh makes them); Laplace
//       solves (P1, CHOLMOD), frames, helix angle from alpha_endo to alpha_epi, sheet angles
//   2b. --vectors V.nii.gz: map the tets' centroids into the image (--align: the mesh -> atlas
//       alignment label-mesh stored, or a new alignment of the image's non-zero vectors, or
//       none), average the vectors there as axes (f f^T), carry them back and renormalise
//   3. write OUT.h5 + OUT.xdmf with fibres (and LDRB sheets) as cell data
//
// Sample runs:
//   map-fibres heart_labelled.h5 heart_fibres.h5
//   map-fibres heart_labelled.h5 heart_fibres.h5 --alpha-endo 70 --alpha-epi -50
//   map-fibres heart_labelled.h5 heart_fibres.h5 --vectors sample_data/atlas/atlas_fibres.nii.gz

#include <CLI/CLI.hpp>

#include <iostream>

#include "anatomy/anatomy.h"
#include "anatomy/fibres.h"
#include "core/atomic_file.h"
#include "image/image_io.h"
#include "io/heart_model_io.h"
#include "tool_main.h"

int main(int argc, char** argv) {
  using namespace proheart;
  CLI::App app{"Rule-based (LDRB) fibre directions for a heart model"};
  std::string in, out;
  LdrbParams p;
  app.add_option("MODEL", in, "Heart model with tagged surfaces (.h5)")->required();
  app.add_option("OUT", out, "Output heart model (.h5; an .xdmf is written beside it)")->required();
  std::string vectors_path, align = "atlas";
  app.add_option("--vectors", vectors_path, "Fibre vector image (3-component NIfTI, world components) instead of LDRB")
      ->check(CLI::ExistingFile);
  app.add_option("--align", align,
                 "With --vectors: atlas (the alignment label-mesh stored; else rigid+scale), rigid+scale, affine, "
                 "or none (the image is in the mesh's frame)")
      ->capture_default_str();
  app.add_option("--alpha-endo", p.alpha_endo_deg, "Helix angle at the endocardium (degrees)")->capture_default_str();
  app.add_option("--alpha-epi", p.alpha_epi_deg, "Helix angle at the epicardium (degrees)")->capture_default_str();
  app.add_option("--beta-endo", p.beta_endo_deg, "Sheet angle at the endocardium (degrees)")->capture_default_str();
  app.add_option("--beta-epi", p.beta_epi_deg, "Sheet angle at the epicardium (degrees)")->capture_default_str();

  return tool_main(app, argc, argv, [&] {
    for (auto [name, v] : {std::pair{"--alpha-endo", p.alpha_endo_deg}, {"--alpha-epi", p.alpha_epi_deg},
                           {"--beta-endo", p.beta_endo_deg}, {"--beta-epi", p.beta_epi_deg}})
      PROHEART_REQUIRE(std::abs(v) <= 90, "", name, "must be within [-90, 90] degrees, got " << v);
    require_not_an_input(out, {in, vectors_path});
    HeartModel model = read_heart_model(in);
    if (!vectors_path.empty()) {
      const VectorImage3 vectors = read_vector_image(vectors_path);
      AffineMap mesh_to_image;
      std::string how = align;
      const nlohmann::json* stored = nullptr;
      if (model.metadata.contains("anatomy") && model.metadata["anatomy"].contains("atlas"))
        stored = &model.metadata["anatomy"]["atlas"]["alignment"]["mesh_to_atlas"];
      if (align == "atlas" && stored) {
        mesh_to_image = affine_map_from_json(*stored, in, "/metadata/anatomy/atlas/alignment/mesh_to_atlas");
        how = "stored atlas alignment";
      } else {
        AlignParams ap;
        ap.method = parse_align_method(align == "atlas" ? "rigid+scale" : align);
        const AtlasAlignment a = align_atlas_to_mesh(model.mesh, vector_support(vectors), ap, vectors_path);
        mesh_to_image = a.mesh_to_atlas;
        how = to_string(ap.method) + " alignment of the vectors' support (RMS " + std::to_string(a.rms_mm) + " mm)";
      }
      const VectorFibres vf = map_vector_fibres(model.mesh, vectors, mesh_to_image, {}, vectors_path);
      model.fibres = vf.fibres;
      model.sheets.resize(0, 3);
      if (model.surfaces.count("lv_endo") && model.surfaces.count("epi"))
        model.sheets = sheets_for_fibres(model.mesh, model.surfaces, vf.fibres, p);  // LDRB's, orthogonal to f
      model.metadata["fibres"] = {{"method", "vector image"}, {"file", vectors_path}, {"alignment", how},
                                  {"tets_interpolated", vf.interpolated}, {"tets_nearest_voxel", vf.nearest},
                                  {"mean_coherence", vf.mean_coherence}, {"model", in}};
      write_heart_model(model, out);
      std::cout << "map-fibres: fibres of " << model.mesh.tet_count() << " tets from " << vectors_path << " ("
                << how << "; " << vf.interpolated << " interpolated, " << vf.nearest
                << " from the nearest voxel; mean coherence " << vf.mean_coherence << ") -> " << out << '\n';
      return 0;
    }
    PROHEART_REQUIRE(model.surfaces.count("lv_endo") && model.surfaces.count("epi"), in, "/surfaces",
                     "the model has no lv_endo/epi surfaces: run label-mesh first");
    const FibreField ff = ldrb_fibres(model.mesh, model.surfaces, p);
    model.fibres = ff.fibres;
    model.sheets = ff.sheets;
    model.metadata["fibres"] = {{"method", "LDRB (Bayer et al. 2012)"}, {"alpha_endo_deg", p.alpha_endo_deg},
                                {"alpha_epi_deg", p.alpha_epi_deg}, {"beta_endo_deg", p.beta_endo_deg},
                                {"beta_epi_deg", p.beta_epi_deg}, {"model", in}};
    write_heart_model(model, out);
    std::cout << "map-fibres: LDRB fibres for " << model.mesh.tet_count() << " tets (helix " << p.alpha_endo_deg
              << " deg endo -> " << p.alpha_epi_deg << " deg epi) -> " << out << '\n';
    return 0;
  });
}
