// surface-from-mask: closed triangle surface of a binary mask (nonzero voxels) or of the
// {value > iso} region of a scalar image, by marching cubes with guaranteed topology, in the
// image's world frame (mm); optional Taubin smoothing and CGAL decimation.
//
// Sample runs:
//   surface-from-mask sample_data/static/labels.nii.gz -o surface.vtp
//   surface-from-mask sample_data/static/image.nii.gz -o surface.ply --iso 120 --smooth 10 --decimate-faces 10000
//   surface-from-mask sample_data/cine/image.nii.gz -o blood.obj --iso 150 --frame 4
//
// Output format from the extension: .vtp, .ply, .obj or .stl. Exit 2 on bad input (unreadable
// image, empty mask, impossible option).

#include <iostream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "image/image_io.h"
#include "surface/surface_from_mask.h"
#include "surface/surface_io.h"
#include "cli.h"

int main(int argc, char** argv) {
  using namespace proheart;
  cli::Tool tool{"surface-from-mask", "Closed triangle surface of a mask or an iso-value of an image (marching cubes)"};
  std::string in, out;
  double iso = 0;
  int frame = -1;
  SurfaceChainParams sp;
  tool.input("image", in, "Mask or scalar 3D image (.nii, .nii.gz, .mhd, .mha, .h5) or DICOM folder");
  tool.output(out, "Output surface (.vtp, .ply, .obj, .stl)");
  tool.frame(frame);
  auto* o_iso = tool.option("--iso", iso, "Iso-value: surface of {value > iso} (not given: the nonzero voxels of a mask)");
  tool.option("--smooth", sp.smooth, "Taubin smoothing iterations (lambda|mu pairs; 0 = none)")->check(CLI::Range(0, 100000));
  tool.option("--decimate-faces", sp.decimate_faces, "Decimate to this many faces (0 = no decimation)")
      ->check(CLI::Range(0, 1 << 30));

  return tool.run(argc, argv, [&] {
    const std::string ext = file_extension(out);
    PROHEART_REQUIRE(ext == ".vtp" || ext == ".ply" || ext == ".obj" || ext == ".stl", out, "--out",
                     "expected a .vtp, .ply, .obj or .stl file name");
    require_not_an_input(out, {in});
    Stopwatch clock;
    SurfaceChainResult r;
    try {
      r = o_iso->count() ? surface_from_iso(frame >= 0 ? read_image_frame<float>(in, frame) : read_image<float>(in), iso, sp)
                         : surface_from_mask(frame >= 0 ? read_image_frame<std::uint8_t>(in, frame)
                                                        : read_image<std::uint8_t>(in),
                                             sp);
    } catch (const InputError& e) {
      if (!e.file().empty()) throw;
      throw InputError(in, "", e.what());  // e.what() starts with the field
    }
    SurfaceWriteOptions wo;
    wo.comment = tool.record().dump();
    write_surface(r.surface, out, wo);
    std::cout << "surface-from-mask: " << r.marching_cubes_faces << " faces from marching cubes"
              << (sp.smooth ? ", smoothed" : "") << " -> " << r.surface.face_count() << " faces, "
              << r.surface.vertex_count() << " vertices";
    if (sp.decimate_faces > 0) std::cout << " (decimation Hausdorff " << r.hausdorff_mm << " mm)";
    std::cout << ", " << clock.elapsed_ms() / 1000 << " s -> " << out << '\n';
    return 0;
  });
}
