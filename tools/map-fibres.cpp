// map-fibres: assigns a fibre direction to every tet of a heart model, with the rule-based LDRB
// method (Bayer et al. 2012), or from a vector image (an atlas's fibres, a DTI eigenvector).
//   1. read the model (.h5)
//   2a. LDRB (default): needs the lv_endo and epi surfaces (label-mesh makes them); Laplace
//       solves (P1, CHOLMOD), frames, helix angle from alpha_endo to alpha_epi, sheet angles
//   2b. --vectors V.nii.gz: map the tets' centroids into the image (--align auto: the mesh -> atlas
//       alignment label-mesh stored, else a rigid+scale alignment of the image's non-zero
//       vectors; or affine, or none), average the vectors there as axes (f f^T), carry them back and renormalise
//   3. write OUT.h5 + OUT.xdmf with fibres (and LDRB sheets) as cell data
//
// Sample runs:
//   mesh-from-image sample_data/static/labels.nii.gz --labels 1 --no-fibres --decimate-faces 3000
//       --cell-size 5 --facet-size 5 --facet-distance 1 -o labelled
//   map-fibres labelled/heart.h5 -o heart_fibres.h5
//   map-fibres labelled/heart.h5 -o heart_fibres70.h5 --alpha-endo 70 --alpha-epi -50
//   map-fibres labelled/heart.h5 -o heart_atlas_fibres.h5 --vectors sample_data/atlas/atlas_fibres.nii.gz

#include <iostream>

#include "anatomy/anatomy.h"
#include "anatomy/fibres.h"
#include "core/atomic_file.h"
#include "image/image_io.h"
#include "io/heart_model_io.h"
#include "cli.h"

int main(int argc, char** argv) {
  using namespace proheart;
  cli::Tool tool{"map-fibres", "Fibre and sheet directions of a heart model: rule-based (LDRB) or from a vector image"};
  std::string in, out;
  LdrbParams p;
  tool.input("model", in, "Heart model with tagged surfaces (.h5 or .xdmf)");
  tool.output(out, "Output heart model (.h5; an .xdmf is written beside it)");
  std::string vectors_path, align = "auto";
  tool.option("--vectors", vectors_path, "Fibre vector image (3-component NIfTI, world components) instead of LDRB")
      ->check(CLI::ExistingFile);
  tool.atlas_align(align);
  const auto angle = CLI::Range(-90.0, 90.0);
  tool.option("--alpha-endo", p.alpha_endo_deg, "Helix angle at the endocardium (degrees)")->check(angle);
  tool.option("--alpha-epi", p.alpha_epi_deg, "Helix angle at the epicardium (degrees)")->check(angle);
  tool.option("--beta-endo", p.beta_endo_deg, "Sheet angle at the endocardium (degrees)")->check(angle);
  tool.option("--beta-epi", p.beta_epi_deg, "Sheet angle at the epicardium (degrees)")->check(angle);

  return tool.run(argc, argv, [&] {
    require_not_an_input(out, {in, vectors_path});
    HeartModel model = read_heart_model(in);
    if (!vectors_path.empty()) {
      const VectorImage3 vectors = read_vector_image(vectors_path);
      AtlasInput atlas;
      atlas.vectors = &vectors;
      atlas.vectors_source = vectors_path;
      AffineMap stored;
      std::string how = choose_atlas_alignment(align, model.metadata, in, atlas, stored);
      if (!atlas.mesh_to_atlas) how += " of the vectors' support";
      Anatomy an;
      an.surfaces = model.surfaces;  // for the sheets
      apply_atlas(model.mesh, atlas, an, p);
      if (!atlas.mesh_to_atlas) how += " (RMS " + std::to_string(an.alignment.rms_mm) + " mm)";
      model.fibres = an.fibres.fibres;
      model.sheets = an.fibres.sheets;
      nlohmann::json fj = an.summary["fibres"];
      fj["alignment"] = how;
      fj["mesh_to_atlas"] = an.summary["atlas"]["alignment"]["mesh_to_atlas"];
      fj["model"] = in;
      fj["made_by"] = tool.record();
      model.metadata["fibres"] = fj;
      write_heart_model(model, out);
      std::cout << "map-fibres: fibres of " << model.mesh.tet_count() << " tets from " << vectors_path << " (" << how
                << "; " << fj["tets_interpolated"] << " interpolated, " << fj["tets_nearest_voxel"]
                << " from the nearest voxel; mean coherence " << fj["mean_coherence"] << ") -> " << out << '\n';
      return 0;
    }
    PROHEART_REQUIRE(model.surfaces.count("lv_endo") && model.surfaces.count("epi"), in, "/surfaces",
                     "the model has no lv_endo/epi surfaces: run label-mesh first");
    const FibreField ff = ldrb_fibres(model.mesh, model.surfaces, p);
    model.fibres = ff.fibres;
    model.sheets = ff.sheets;
    model.metadata["fibres"] = {{"method", "LDRB (Bayer et al. 2012)"}, {"alpha_endo_deg", p.alpha_endo_deg},
                                {"alpha_epi_deg", p.alpha_epi_deg}, {"beta_endo_deg", p.beta_endo_deg},
                                {"beta_epi_deg", p.beta_epi_deg}, {"model", in}, {"made_by", tool.record()}};
    write_heart_model(model, out);
    std::cout << "map-fibres: LDRB fibres for " << model.mesh.tet_count() << " tets (helix " << p.alpha_endo_deg
              << " deg endo -> " << p.alpha_epi_deg << " deg epi) -> " << out << '\n';
    return 0;
  });
}
