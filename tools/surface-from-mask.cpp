// surface-from-mask: closed triangle surface of a binary mask (nonzero voxels) or of the
// {value > iso} region of a scalar image, by marching cubes with guaranteed topology, in the
// image's world frame (mm); optional Taubin smoothing and CGAL decimation.
//
// Sample runs:
//   surface-from-mask mask.nii.gz surface.vtp
//   surface-from-mask image.nii.gz surface.ply --iso 120 --smooth 10 --decimate-faces 10000
//   surface-from-mask cine_dicom/ blood.vtp --iso 300 --frame 19   (a DICOM folder, frame 19)
//
// Output format from the extension: .vtp, .ply, .obj or .stl. Exit 2 on bad input (unreadable
// image, empty mask, impossible option).

#include <CLI/CLI.hpp>

#include <iostream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "image/image_io.h"
#include "surface/decimate.h"
#include "surface/marching_cubes.h"
#include "surface/smoothing.h"
#include "surface/surface_io.h"
#include "tool_main.h"

int main(int argc, char** argv) {
  using namespace proheart;
  CLI::App app{"Closed triangle surface of a mask or an iso-value of an image (marching cubes)"};
  std::string in, out;
  double iso = 0;
  int smooth = 0, decimate_faces = 0, frame = -1;
  app.add_option("IMAGE", in, "Mask or scalar 3D image (.nii, .nii.gz, .mhd, .mha, .h5) or DICOM folder")->required();
  app.add_option("--frame", frame, "Frame to read from a 4D image or DICOM folder (0-based; default: the image must be 3D)")->check(CLI::NonNegativeNumber);
  app.add_option("OUT", out, "Output surface (.vtp, .ply, .obj, .stl)")->required();
  auto* o_iso = app.add_option("--iso", iso, "Iso-value: surface of {value > iso} (default: nonzero voxels of a mask)");
  app.add_option("--smooth", smooth, "Taubin smoothing iterations (lambda|mu pairs; 0 = none)")->capture_default_str();
  app.add_option("--decimate-faces", decimate_faces, "Decimate to this many faces (0 = no decimation)")
      ->capture_default_str();

  return tool_main(app, argc, argv, [&] {
    PROHEART_REQUIRE(smooth >= 0, "", "--smooth", "must be >= 0, got " << smooth);
    PROHEART_REQUIRE(decimate_faces >= 0, "", "--decimate-faces", "must be >= 0, got " << decimate_faces);
    const std::string ext = file_extension(out);
    PROHEART_REQUIRE(ext == ".vtp" || ext == ".ply" || ext == ".obj" || ext == ".stl", out, "OUT",
                     "expected a .vtp, .ply, .obj or .stl file name");
    require_not_an_input(out, {in});
    PROHEART_DEBUG("options: image " << in << ", out " << out << ", iso "
                                     << (o_iso->count() ? std::to_string(iso) : "mask") << ", smooth " << smooth
                                     << ", decimate-faces " << decimate_faces << ", frame " << frame);
    Stopwatch clock;
    TriMesh s;
    if (o_iso->count()) {
      s = marching_cubes(frame >= 0 ? read_image_frame<float>(in, frame) : read_image<float>(in), iso);
    } else {
      s = marching_cubes(frame >= 0 ? read_image_frame<std::uint8_t>(in, frame) : read_image<std::uint8_t>(in));
    }
    PROHEART_REQUIRE(s.face_count() > 0, in, o_iso->count() ? "--iso" : "mask",
                     "the region is empty: no voxel " << (o_iso->count() ? "above the iso-value" : "is nonzero"));
    const auto faces_mc = s.face_count();
    if (smooth > 0) {
      TaubinParams tp;
      tp.iterations = smooth;
      taubin_smooth(s, tp);
    }
    double hausdorff = 0;
    if (decimate_faces > 0) {
      DecimateParams dp;
      dp.target_faces = decimate_faces;
      DecimateResult d = decimate(s, dp);
      s = std::move(d.mesh);
      hausdorff = d.hausdorff_mm;
    }
    write_surface(s, out);
    std::cout << "surface-from-mask: " << faces_mc << " faces from marching cubes"
              << (smooth ? ", smoothed" : "") << " -> " << s.face_count() << " faces, " << s.vertex_count()
              << " vertices";
    if (decimate_faces > 0) std::cout << " (decimation Hausdorff " << hausdorff << " mm)";
    std::cout << ", " << clock.elapsed_ms() / 1000 << " s -> " << out << '\n';
    return 0;
  });
}
