// contours-to-labels: expert LV contours (Sunnybrook Cardiac Data text files) rasterised into
// label images on the grid of the DICOM series they were drawn on, one per contoured phase:
// 0 background, 1 LV cavity (inside the endocardial contour), 2 LV myocardium (inside the
// epicardial contour and outside the endocardial one, on slices with an epicardial contour).
// The contour files are matched to their DICOM images by the image number of their names
// (InstanceNumber); the frame conventions are those of lib/image/contours.h.
//
// Outputs in -o OUT_DIR:
//   labels_phase<PP>.nii.gz  int32 labels of frame PP (0-based frame index of the series, as
//                            read_sequence and --frame count them) on the series' grid
//   contours.json            per phase: the file, the frame time (mean TriggerTime, ms), the
//                            slices with endo / epi contours, cavity and myocardium voxel counts
//                            and volumes (mL, voxel count x voxel volume: slice summation); the
//                            series, the grid and every contour file with its image, slice, phase
//
// Sample runs:
//   contours-to-labels ../shared/data/sunnybrook-SCD0000301/dicom \
//       ../shared/data/sunnybrook-SCD0000301/contours -o scd301-labels      (not run: data outside the repo)
//   mesh-from-image scd301-labels/labels_phase19.nii.gz --labels 2 --lv-label 1 -o m   (not run: needs the above)
//
// Prints one line per phase (volumes). Exit status: 0 done, 2 bad input (a folder that is not one
// DICOM series, a contour file with garbage, no or too few points, an image number not in the
// series, an output folder that is an input); nothing is written then.

#include <cstdio>
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "core/output_set.h"
#include "image/contours.h"
#include "image/image_io.h"
#include "io/report.h"
#include "cli.h"

namespace fs = std::filesystem;
using namespace proheart;

int main(int argc, char** argv) {
  cli::Tool tool{"contours-to-labels", "Label images (0 background, 1 LV cavity, 2 LV myocardium) on a DICOM series' grid from "
               "Sunnybrook expert contour files, one per contoured phase, with their volumes"};
  std::string dicom_dir, contour_dir, out_dir;
  tool.input("dicom_dir", dicom_dir, "Folder of the DICOM series the contours were drawn on");
  tool.input("contour_dir", contour_dir,
             "Folder of contour files IM-<s>-<n>-icontour-<who>.txt (endo) and -ocontour- (epi), searched recursively");
  tool.output(out_dir, "Output folder (created)");

  return tool.run(argc, argv, [&] {
    const fs::path out(out_dir);
    std::error_code ec;
    for (const fs::path& in : {fs::path(dicom_dir), fs::path(contour_dir)})
      PROHEART_REQUIRE(!fs::exists(out, ec) || !fs::equivalent(out, in, ec), out_dir, "--out",
                       "is the input folder " << in.string() << ": give another output folder");
    check_output_folder(out);  // before the work, not after it
    PROHEART_DEBUG("contours-to-labels: DICOM " << dicom_dir << ", contours " << contour_dir << ", out " << out_dir);

    const DicomSeriesInfo series = read_dicom_series_info(dicom_dir);
    const std::vector<ExpertContour> contours = read_sunnybrook_contours(series, contour_dir);
    const std::vector<ContouredPhase> phases = contoured_phases(series, contours);

    nlohmann::json j;
    j["tool"] = "contours-to-labels (proheart " + version() + ")";
    j["dicom_folder"] = dicom_dir;
    j["contour_folder"] = contour_dir;
    j["series_instance_uid"] = series.series_uid;
    j["series_description"] = series.series_description;
    const ImageGeometry& g = series.geometry;
    j["grid"] = {{"dims", {g.dims.x(), g.dims.y(), g.dims.z()}},
                 {"spacing_mm", {g.spacing().x(), g.spacing().y(), g.spacing().z()}},
                 {"voxel_volume_mm3", g.voxel_volume()},
                 {"affine_ras", nlohmann::json::array()}};
    for (int r = 0; r < 4; ++r)
      j["grid"]["affine_ras"].push_back({g.affine(r, 0), g.affine(r, 1), g.affine(r, 2), g.affine(r, 3)});
    j["labels"] = {{"0", "background"}, {"1", "LV cavity"}, {"2", "LV myocardium"}};
    j["conventions"] =
        "phase: 0-based frame index of the series (frames ordered by TriggerTime); slice: k along the DICOM normal "
        "row x column; contour x = column, y = row, pixel centres at integer coordinates; volumes = voxel count x "
        "voxel volume";
    j["phases"] = nlohmann::json::array();
    std::vector<std::string> names;
    for (const auto& p : phases) {
      char name[64];
      std::snprintf(name, sizeof name, "labels_phase%02d.nii.gz", p.phase);
      names.push_back(name);
      j["phases"].push_back({{"phase", p.phase},
                             {"file", name},
                             {"trigger_time_ms", p.time_ms},
                             {"endo_slices", p.endo_slices},
                             {"epi_slices", p.epi_slices},
                             {"cavity_voxels", p.cavity_voxels},
                             {"cavity_ml", p.cavity_ml},
                             {"myocardium_voxels", p.myocardium_voxels},
                             {"myocardium_ml", p.myocardium_ml}});
    }
    j["contours"] = nlohmann::json::array();
    for (const auto& c : contours)
      j["contours"].push_back({{"file", c.file.string()},
                               {"kind", contour_kind_name(c.kind)},
                               {"image_number", c.image_number},
                               {"image", c.image.string()},
                               {"slice", c.slice},
                               {"phase", c.phase},
                               {"points", c.pixels.size()}});

    OutputSet set(out, "contours.json");  // one set (core/output_set.h), contours.json (listing it) last
    j["made_by"] = tool.record();
    NiftiWriteOptions how_made;
    how_made.comment = j["made_by"].dump();
    for (std::size_t n = 0; n < phases.size(); ++n) write_image(phases[n].labels, set.staged(names[n]), how_made);
    write_json_file(j, set.staged("contours.json"));
    set.commit();  // contours.json last: it lists the labels files, its presence says they are complete
    for (std::size_t n = 0; n < phases.size(); ++n) {
      const auto& p = phases[n];
      std::printf("contours-to-labels: phase %d (%.0f ms): %zu endo and %zu epi contours, cavity %.1f mL, "
                  "myocardium %.1f mL -> %s\n",
                  p.phase, p.time_ms, p.endo_slices.size(), p.epi_slices.size(), p.cavity_ml, p.myocardium_ml,
                  (out / names[n]).string().c_str());
    }
    return 0;
  });
}
