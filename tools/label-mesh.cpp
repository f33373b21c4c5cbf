// label-mesh: tags the boundary surfaces of a heart model (lv_endo, rv_endo, epi, base),
// computes its LV axes and AHA 17-segment labels, labels its tets with the zones of an atlas,
// and writes the model back.
//   1. read the model (.h5)
//   2. tag the surfaces from the label image the mesh came from (--labels), or from geometry
//   3. LV long axis, apex, RV insertions; AHA segments per tet (0 = RV free wall)
//   4. with --atlas: align the atlas myocardium to the mesh (moments, then rigid+scale or affine
//      ICP), label each tet by majority vote of the atlas voxel centres inside it
//   5. write OUT.h5 + OUT.xdmf with the surfaces, the aha and labels cell data, the axes and the
//      atlas alignment (mesh -> atlas matrix, reused by map-fibres) in metadata
//
// Sample runs:
//   label-mesh heart.h5 heart_labelled.h5 --labels sample_data/static/labels.nii.gz
//   label-mesh heart.h5 heart_labelled.h5            (no image: surfaces from geometry)
//   label-mesh heart.h5 heart_labelled.h5 --labels sample_data/static/labels.nii.gz
//       --atlas sample_data/atlas/atlas_zones.nii.gz
//   label-mesh heart.h5 heart_labelled.h5 --labels labels_4d.nii.gz --frame 19   (the ED frame)

#include <CLI/CLI.hpp>

#include <iostream>

#include "anatomy/anatomy.h"
#include "core/atomic_file.h"
#include "image/image_io.h"
#include "io/heart_model_io.h"
#include "tool_main.h"

int main(int argc, char** argv) {
  using namespace proheart;
  CLI::App app{"Tag a heart model's surfaces and label its tets with AHA segments"};
  std::string in, out, labels_path;
  AnatomyParams p;
  p.fibres = false;
  app.add_option("MODEL", in, "Heart model (.h5)")->required();
  app.add_option("OUT", out, "Output heart model (.h5; an .xdmf is written beside it)")->required();
  app.add_option("--labels", labels_path,
                 "Label image the mesh was made from (cavity labels give the endocardia; .nii, .nii.gz, .mhd, .mha, "
                 ".h5 or DICOM folder)");
  int frame = -1;
  app.add_option("--frame", frame,
                 "Frame of a 4D --labels image (0-based, the frame the mesh was made from; default: it must be 3D)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--lv-label", p.tags.lv_blood_label, "LV cavity label in --labels")->capture_default_str();
  app.add_option("--rv-label", p.tags.rv_blood_label, "RV cavity label in --labels")->capture_default_str();
  app.add_option("--base-angle", p.tags.base_angle_deg, "Max angle (degrees) between a base triangle's normal and the base direction")
      ->capture_default_str();
  std::string atlas_path, align = "rigid+scale";
  app.add_option("--atlas", atlas_path, "Atlas zone image (label per voxel, 0 outside the myocardium)")
      ->check(CLI::ExistingFile);
  app.add_option("--align", align, "Alignment of the atlas to the mesh: rigid+scale, affine or none (already aligned)")
      ->capture_default_str();
  app.add_option("--lv-wall-factor", p.aha.lv_wall_factor,
                 "Tets farther from the LV endocardium than this many LV wall thicknesses are RV free wall")
      ->capture_default_str();

  return tool_main(app, argc, argv, [&] {
    PROHEART_REQUIRE(p.aha.lv_wall_factor > 0, "", "--lv-wall-factor", "must be > 0");
    AtlasInput atlas;
    atlas.align.method = parse_align_method(align);
    PROHEART_REQUIRE(frame < 0 || !labels_path.empty(), "", "--frame", "needs --labels (the frame is one of its frames)");
    require_not_an_input(out, {in, labels_path, atlas_path});
    HeartModel model = read_heart_model(in);
    Labels3 labels, zones;
    if (!labels_path.empty())
      labels = frame >= 0 ? read_image_frame<std::int32_t>(labels_path, frame) : read_image<std::int32_t>(labels_path);
    if (!atlas_path.empty()) {
      zones = read_image<std::int32_t>(atlas_path);
      atlas.zones = &zones;
      atlas.zones_source = atlas_path;
    }
    p.geometry_tags.base_angle_deg = p.tags.base_angle_deg;
    const Anatomy an = build_anatomy(model.mesh, labels_path.empty() ? nullptr : &labels, p, atlas);
    model.surfaces = an.surfaces;
    model.aha = an.aha;
    if (!an.zones.empty()) model.labels = an.zones;
    model.metadata["anatomy"] = an.summary;
    model.metadata["label-mesh"] = {{"model", in},
                                    {"labels", labels_path},
                                    {"labels_frame", frame},
                                    {"lv_label", p.tags.lv_blood_label},
                                    {"rv_label", p.tags.rv_blood_label},
                                    {"lv_wall_factor", p.aha.lv_wall_factor},
                                    {"atlas", atlas_path},
                                    {"align", align}};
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
