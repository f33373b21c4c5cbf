// label-mesh: tags the boundary surfaces of a heart model (lv_endo, rv_endo, epi, base),
// computes its LV axes and AHA 17-segment labels, labels its tets with the zones of an atlas,
// and writes the model back.
//   1. read the model (.h5)
//   2. tag the surfaces from the label image the mesh came from (--label-image), or from geometry
//   3. LV long axis, apex, RV insertions; AHA segments per tet (0 = RV free wall)
//   4. with --atlas: align the atlas myocardium to the mesh (--align auto: the alignment an earlier
//      atlas step stored in the model, else moments then rigid+scale ICP; or affine), label each
//      tet by majority vote of the atlas voxel centres inside it
//   5. write OUT.h5 + OUT.xdmf with the surfaces, the aha and labels cell data, the axes and the
//      atlas alignment (mesh -> atlas matrix, reused by map-fibres) in metadata
//
// Sample runs:
//   mesh-from-image sample_data/static/labels.nii.gz --labels 1 --no-anatomy --decimate-faces 3000
//       --cell-size 5 --facet-size 5 --facet-distance 1 -o bare
//   label-mesh bare/heart.h5 -o heart_labelled.h5 --label-image sample_data/static/labels.nii.gz
//   label-mesh bare/heart.h5 -o heart_geometry.h5            (no image: surfaces from geometry)
//   label-mesh bare/heart.h5 -o heart_atlas.h5 --label-image sample_data/static/labels.nii.gz
//       --atlas sample_data/atlas/atlas_zones.nii.gz
//   label-mesh bare/heart.h5 -o heart_cine.h5 --label-image sample_data/cine/labels.nii.gz --frame 0

#include <iostream>

#include "anatomy/anatomy.h"
#include "core/atomic_file.h"
#include "image/image_io.h"
#include "io/heart_model_io.h"
#include "cli.h"

int main(int argc, char** argv) {
  using namespace proheart;
  cli::Tool tool{"label-mesh", "Tag a heart model's surfaces and label its tets with AHA segments and atlas zones"};
  std::string in, out, labels_path;
  AnatomyParams p;
  p.fibres = false;
  tool.input("model", in, "Heart model (.h5 or .xdmf)");
  tool.output(out, "Output heart model (.h5; an .xdmf is written beside it)");
  tool.option("--label-image", labels_path,
              "Label image the mesh was made from (its cavity labels give the endocardia; .nii, .nii.gz, .mhd, .mha, "
              ".h5 or DICOM folder)");
  int frame = -1;
  tool.frame(frame, "the --label-image (the frame the mesh was made from)");
  tool.option("--lv-label", p.tags.lv_blood_label, "LV cavity label of the --label-image");
  tool.option("--rv-label", p.tags.rv_blood_label, "RV cavity label of the --label-image");
  tool.option("--base-angle", p.tags.base_angle_deg, "Max angle (degrees) between a base triangle's normal and the base direction")
      ->check(CLI::Range(0.0, 90.0));
  std::string atlas_path, align = "auto";
  tool.option("--atlas", atlas_path, "Atlas zone image (label per voxel, 0 outside the myocardium)")
      ->check(CLI::ExistingFile);
  tool.atlas_align(align);
  tool.option("--lv-wall-factor", p.aha.lv_wall_factor,
              "Tets farther from the LV endocardium than this many LV wall thicknesses are RV free wall")
      ->check(CLI::PositiveNumber);

  return tool.run(argc, argv, [&] {
    PROHEART_REQUIRE(frame < 0 || !labels_path.empty(), "", "--frame", "needs --label-image (the frame is one of its frames)");
    require_not_an_input(out, {in, labels_path, atlas_path});
    HeartModel model = read_heart_model(in);
    AtlasInput atlas;
    AffineMap stored;
    Labels3 labels, zones;
    if (!labels_path.empty())
      labels = frame >= 0 ? read_image_frame<std::int32_t>(labels_path, frame) : read_image<std::int32_t>(labels_path);
    if (!atlas_path.empty()) {
      zones = read_image<std::int32_t>(atlas_path);
      atlas.zones = &zones;
      atlas.zones_source = atlas_path;
    }
    choose_atlas_alignment(align, model.metadata, in, atlas, stored);
    p.geometry_tags.base_angle_deg = p.tags.base_angle_deg;
    const Anatomy an = build_anatomy(model.mesh, labels_path.empty() ? nullptr : &labels, p, atlas);
    model.surfaces = an.surfaces;
    model.aha = an.aha;
    if (!an.zones.empty()) model.labels = an.zones;
    model.metadata["anatomy"] = an.summary;
    model.metadata["label-mesh"] = tool.record();
    write_heart_model(model, out);
    std::cout << "label-mesh: " << model.mesh.tet_count() << " tets;";
    for (const auto& [name, tri] : model.surfaces) std::cout << ' ' << name << ' ' << tri.rows();
    std::cout << " triangles; LV length " << an.axes.length_mm << " mm; AHA segments 1-17";
    if (!an.zones.empty()) {
      const auto& lab = an.summary["atlas"]["labelling"];
      std::cout << "; atlas zones (alignment RMS " << an.alignment.rms_mm << " mm, scale " << an.alignment.mesh_to_atlas.scale()
                << "; " << lab["tets_by_vote"] << " tets by vote, " << lab["tets_by_centroid"] << " by centroid, "
                << lab["tets_by_nearest"] << " by nearest voxel, " << lab["tets_unlabelled"] << " unlabelled)";
    }
    std::cout << " -> " << out << '\n';
    return 0;
  });
}
