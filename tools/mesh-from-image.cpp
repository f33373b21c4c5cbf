// mesh-from-image: the whole meshing path of the seed, from a 3D image to the heart model.
//   1. read the image (NIfTI, MetaImage, HDF5, DICOM folder; --frame F: one frame of a 4D one)
//   2. thick slices (slice spacing > 2x the in-plane spacing, or --thick-slices on): shape-based
//      interpolation onto ~isotropic voxels (--slice-spacing), the LV cavity closed at the apex
//      when the stack stops before it (image/shape_interpolation.h); then select the myocardium:
//      an intensity range (--range LO HI, the mask is interpolated) or labels (--labels L...)
//   3. clean up: morphological closing (--closing-mm), keep the largest component (--connectivity)
//   4. marching cubes (closed, manifold surface in world mm), optional Taubin smoothing
//   5. decimation (CGAL edge collapse, Garland-Heckbert), Hausdorff distance reported
//   6. tetrahedra (CGAL Mesh_3, polyhedral domain: the cavities are holes), or with
//      --label-domain straight from the cleaned mask (labelled-image domain)
//   7. anatomy (lib/anatomy): surfaces lv_endo/rv_endo/epi/base tagged from the cavity labels of a
//      label image (--lv-label, --rv-label) or from geometry, LV axes, AHA segments; with --atlas,
//      atlas zones per tet (aligned by moments + ICP, majority vote of the voxels inside each
//      tet); fibres from --atlas-fibres (a vector image) or else rule-based (LDRB)
//   8. write DIR/NAME.h5 + NAME.xdmf (heart model), NAME.vtu, NAME_surface.vtp, NAME_quality.json as
//      one set (core/output_set.h): staged, renamed into place, the quality JSON (listing them) last
// Each stage's time is printed (info), then a one-line summary on stdout.
//
// Sample runs:
//   mesh-from-image sample_data/static/labels.nii.gz --labels 1 -o out/
//   mesh-from-image sample_data/static/labels.nii.gz --labels 1 -o out-atlas/
//       --atlas sample_data/atlas/atlas_zones.nii.gz --atlas-fibres sample_data/atlas/atlas_fibres.nii.gz
//   mesh-from-image sample_data/static/image.nii.gz --range 100 400 --closing-mm 2 --decimate-faces 3000
//       --cell-size 5 --facet-size 5 --facet-distance 0.8 -o out-image/ --name patient1 --no-anatomy
//   mesh-from-image SCD0000301_frame20_gt.nii.gz --labels 2 --lv-label 1 -o out/sunnybrook   (not run:
//       the Sunnybrook case; 1.29 x 1.29 x 8 mm cine labels: interpolated to 1.33 mm slices, apex closed)
//
// The image -> tetrahedra chain is tetmesh/mesh_from_image.h; this tool parses, calls, writes.

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include "anatomy/anatomy.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "core/output_set.h"
#include "image/image_io.h"
#include "io/heart_model_io.h"
#include "io/report.h"
#include "surface/surface_from_mask.h"
#include "surface/surface_io.h"
#include "tetmesh/mesh_from_image.h"
#include "tetmesh/quality.h"
#include "tetmesh/vtu_io.h"
#include "cli.h"

int main(int argc, char** argv) {
  using namespace proheart;
  namespace fs = std::filesystem;
  cli::Tool tool{"mesh-from-image",
                 "Image -> myocardium mask -> surface -> decimated surface -> tetrahedra -> heart model"};
  std::string in, out_dir, name = "heart";
  std::vector<double> range;
  std::vector<int> labels;
  double closing_mm = 0;
  bool label_domain = false;
  cli::MaskCleanup cleanup;
  SurfaceChainParams sp;
  sp.decimate_faces = MeshFromImageParams{}.decimate_faces;
  TetCriteria c = MeshFromImageParams::default_criteria();
  int frame = -1;
  tool.input("image", in, "3D image (.nii, .nii.gz, .mhd, .mha, .h5) or DICOM folder (with --frame)");
  tool.output(out_dir, "Output folder (created if absent)");
  tool.option("--name", name, "Stem of the output files");
  tool.frame(frame, "the image");
  auto* o_thr = tool.option("--range", range, "Intensity range LO HI of the myocardium (an intensity image)")->expected(2);
  auto* o_lab = tool.option("--labels", labels, "Labels of the myocardium (a label image)")->expected(1, -1);
  o_thr->excludes(o_lab);
  tool.option("--closing-mm", closing_mm, "Morphological closing radius (mm, 0 = none)")->check(CLI::Range(0.0, 1e3));
  tool.mask_cleanup(cleanup, /*with_fill=*/false);
  tool.option("--smooth", sp.smooth, "Taubin smoothing iterations of the surface (0 = none)")->check(CLI::Range(0, 100000));
  tool.option("--decimate-faces", sp.decimate_faces, "Faces after decimation (0 = no decimation)")
      ->check(CLI::Range(0, 1 << 30));
  tool.mesh_criteria(c);
  bool anatomy = true, fibres = true;
  AnatomyParams ap;
  tool.option("--lv-label", ap.tags.lv_blood_label, "LV cavity label of a --labels image (surface tags)");
  tool.option("--rv-label", ap.tags.rv_blood_label, "RV cavity label of a --labels image (surface tags)");
  tool.flag("!--no-anatomy", anatomy, "Skip surface tags, AHA segments and fibres (one surface named boundary)");
  tool.flag("!--no-fibres", fibres, "Skip the fibres");
  const auto angle = CLI::Range(-90.0, 90.0);
  tool.option("--alpha-endo", ap.ldrb.alpha_endo_deg, "Fibre helix angle at the endocardium (degrees)")->check(angle);
  tool.option("--alpha-epi", ap.ldrb.alpha_epi_deg, "Fibre helix angle at the epicardium (degrees)")->check(angle);
  std::string atlas_path, atlas_fibres_path, align = "auto";
  tool.option("--atlas", atlas_path, "Atlas zone image: label each tet with its zone")->check(CLI::ExistingFile);
  tool.option("--atlas-fibres", atlas_fibres_path,
              "Fibre vector image in the atlas's frame (or, without --atlas, aligned by its own support): "
              "fibres from it instead of LDRB")
      ->check(CLI::ExistingFile);
  tool.atlas_align(align);
  tool.flag("--label-domain", label_domain,
            "Mesh the cleaned mask directly (CGAL labelled-image domain) instead of the decimated surface");
  std::string thick = "auto";
  double thick_ratio = 2.0, slice_spacing = 0;
  tool.option("--thick-slices", thick,
              "Shape-based interpolation of thick slices: auto (when the slice spacing exceeds --thick-ratio x "
              "the in-plane spacing), on or off")
      ->check(CLI::IsMember({"auto", "on", "off"}));
  tool.option("--thick-ratio", thick_ratio, "Slice / in-plane spacing ratio above which auto interpolates")
      ->check(CLI::Range(1e-6, 1e6));
  tool.option("--slice-spacing", slice_spacing,
              "Slice spacing after interpolation (mm; 0 = the in-plane spacing), rounded to a whole divisor of the "
              "input's")
      ->check(CLI::Range(0.0, 1e4));

  return tool.run(argc, argv, [&] {
    PROHEART_REQUIRE(o_thr->count() || o_lab->count(), "", "--range/--labels",
                     "give the myocardium as an intensity range (--range LO HI) or labels (--labels L...)");
    check_criteria(c);
    MeshFromImageParams mp;
    mp.thick_slices = parse_thick_slice_mode(thick, "--thick-slices");
    AtlasInput atlas;
    AffineMap no_stored_alignment;
    PROHEART_REQUIRE(anatomy || (atlas_path.empty() && atlas_fibres_path.empty()), "", "--no-anatomy",
                     "--atlas and --atlas-fibres need the anatomy stage");
    PROHEART_REQUIRE(fibres || atlas_fibres_path.empty(), "", "--no-fibres", "--atlas-fibres needs the fibres");
    const fs::path dir(out_dir);
    const fs::path h5 = dir / (name + ".h5"), vtu = dir / (name + ".vtu"),
                   vtp = dir / (name + "_surface.vtp"), qjson = dir / (name + "_quality.json");
    for (const auto& p : {h5, dir / (name + ".xdmf"), vtu, vtp, qjson})
      require_not_an_input(p, {in, atlas_path, atlas_fibres_path});
    check_output_folder(dir);  // before the work, not after it
    // The atlas is read before any work, so a bad file fails fast.
    Labels3 zones;
    VectorImage3 atlas_vectors;
    if (!atlas_path.empty()) {
      zones = read_image<std::int32_t>(atlas_path);
      atlas.zones = &zones;
      atlas.zones_source = atlas_path;
    }
    if (!atlas_fibres_path.empty()) {
      atlas_vectors = read_vector_image(atlas_fibres_path);
      atlas.vectors = &atlas_vectors;
      atlas.vectors_source = atlas_fibres_path;
    }

    choose_atlas_alignment(align, nlohmann::json::object(), in, atlas, no_stored_alignment);
    const nlohmann::json record = tool.record();

    nlohmann::json times = nlohmann::json::object();
    Stopwatch total, clock;
    Progress progress("mesh-from-image", 7);
    auto stage = [&](const char* key, std::size_t done) {
      const double ms = clock.elapsed_ms();
      times[key] = ms;
      PROHEART_INFO("stage " << key << ": " << ms / 1000 << " s");
      progress.update(done);
      clock.reset();
    };

    // 1-6. image -> [thick-slice interpolation] -> mask -> cleanup -> surface -> tetrahedra
    mp.threshold = o_thr->count() > 0;
    if (mp.threshold) {
      PROHEART_REQUIRE(range[0] <= range[1], "", "--range", "LO must be <= HI, got " << range[0] << " " << range[1]);
      mp.lo = range[0];
      mp.hi = range[1];
    }
    mp.labels = labels;
    mp.closing_mm = closing_mm;
    mp.keep_largest = cleanup.keep_largest;
    mp.connectivity = cleanup.connectivity;
    mp.smooth = sp.smooth;
    mp.decimate_faces = sp.decimate_faces;
    mp.label_domain = label_domain;
    mp.criteria = c;
    mp.thick_ratio = thick_ratio;
    mp.interpolation.slice_spacing_mm = slice_spacing;
    if (!mp.threshold && anatomy && !labels.empty()) {
      // The apex closure: the LV cavity closed by the (first) myocardium label.
      mp.interpolation.cavity_label = ap.tags.lv_blood_label;
      mp.interpolation.wall_label = labels.front();
    }
    mp.source = in;
    mp.labels_field = "--labels";
    mp.threshold_field = "--range";
    Labels3 L0;
    Image3<float> intensity;
    if (mp.threshold)
      intensity = frame >= 0 ? read_image_frame<float>(in, frame) : read_image<float>(in);
    else
      L0 = frame >= 0 ? read_image_frame<std::int32_t>(in, frame) : read_image<std::int32_t>(in);
    std::size_t stage_no = 0;
    const MeshFromImageResult mr = mesh_from_image(L0, intensity, mp, [&](const char* key) { stage(key, ++stage_no); });
    L0 = Labels3();
    intensity = Image3<float>();
    const Labels3& L = mr.labels;  // the label image the mesh came from, for the surface tags
    if (mr.interpolated) use_short_axis_base(mr.interpolation, ap);
    const TetMesh& mesh = mr.mesh;
    const TetQuality& q = mr.quality;
    const TriMesh& surface = mr.surface;
    const std::size_t voxels = mr.mask_voxels;
    const auto mc_faces = mr.marching_cubes_faces;
    const double hausdorff = mr.hausdorff_mm;

    // 7. anatomy
    HeartModel model;
    model.mesh = mesh;
    FieldMap cell_data;
    std::string anatomy_summary = "no anatomy";
    if (anatomy) {
      ap.fibres = fibres;
      const Anatomy an = build_anatomy(mesh, o_lab->count() ? &L : nullptr, ap, atlas);
      model.surfaces = an.surfaces;
      model.aha = an.aha;
      if (!an.zones.empty()) {
        model.labels = an.zones;
        cell_data["zones"] = Eigen::Map<const Eigen::VectorXi>(an.zones.data(), static_cast<Eigen::Index>(an.zones.size())).cast<double>();
      }
      model.fibres = an.fibres.fibres;
      model.sheets = an.fibres.sheets;
      model.metadata["anatomy"] = an.summary;
      cell_data["aha"] = Eigen::Map<const Eigen::VectorXi>(an.aha.data(), static_cast<Eigen::Index>(an.aha.size())).cast<double>();
      if (fibres) cell_data["fibres"] = an.fibres.fibres;
      std::ostringstream as;
      as << "surfaces";
      for (const auto& [sname, tri] : an.surfaces) as << ' ' << sname;
      as << ", AHA segments";
      if (!an.zones.empty())
        as << ", atlas zones (alignment RMS " << an.alignment.rms_mm << " mm, scale " << an.alignment.mesh_to_atlas.scale() << ")";
      if (fibres) as << ", fibres " << (atlas.vectors ? "from " + atlas_fibres_path : std::string("LDRB"));
      anatomy_summary = as.str();
    } else {
      model.surfaces["boundary"] = boundary_faces(mesh);
    }
    stage("anatomy", 6);

    // 8. outputs, as one set: staged, then renamed into place with the quality JSON last
    OutputSet set(dir, qjson.filename().string());
    nlohmann::json quality = mr.to_json();
    model.metadata["source_image"] = in;
    model.metadata["tool"] = "mesh-from-image";
    model.metadata["made_by"] = record;
    model.metadata["meshing"] = quality;
    write_heart_model(model, set.staged(h5.filename()));
    VtkWriteOptions vo;
    vo.comment = record.dump();
    write_vtu(set.staged(vtu.filename()), mesh, {}, cell_data, vo);
    SurfaceWriteOptions so;
    so.comment = vo.comment;
    write_surface(surface, set.staged(vtp.filename()), so);
    stage("write", 7);
    progress.finish();
    quality["times_ms"] = times;
    quality["made_by"] = record;
    write_json_file(quality, set.staged(qjson.filename()));
    set.commit();
    std::cout << "mesh-from-image: " << voxels << " voxels"
              << (mr.interpolated ? " (thick slices interpolated to " +
                                        std::to_string(mr.interpolation.output_slice_spacing_mm).substr(0, 5) + " mm)"
                                  : std::string())
              << " -> " << mc_faces << " -> " << surface.face_count()
              << " faces (Hausdorff " << hausdorff << " mm) -> " << q.tets << " tets, " << mesh.point_count()
              << " points, min dihedral " << q.min_dihedral_deg << " deg, " << q.inverted << " inverted; "
              << anatomy_summary << "; "
              << total.elapsed_ms() / 1000 << " s -> " << h5.string() << '\n';
    return 0;
  });
}
