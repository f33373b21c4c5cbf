// image-morphology: binary erosion, dilation, opening or closing of a mask with a Euclidean ball
// whose radius is in mm (round in mm on anisotropic voxels), computed through the exact
// linear-time distance transform, so any radius costs about the same. Outside the grid counts as
// background (a mask touching the border erodes away from it; closing may reach beyond the grid
// and so always contains the mask). Afterwards keeps the largest component (as every proheart
// tool that makes a mask; --keep-all keeps them all) and optionally fills holes. The output is a
// uint8 0/1 mask on the input's grid.
//
// Sample runs:
//   image-threshold sample_data/static/labels.nii.gz -o mask.nii.gz --range 1 1
//   image-morphology mask.nii.gz -o eroded.nii.gz --op erode --radius 3
//   image-morphology mask.nii.gz -o closed.nii.gz --op close --radius 5 --fill-holes
//   image-morphology mask.nii.gz -o opened.nii.gz --op open --radius 2 --keep-all --connectivity 26
//   image-morphology sample_data/cine/labels.nii.gz -o es_closed.nii.gz --op close --radius 3 --frame 4
//
// Prints one line: the operation, the radius in mm and in voxels along each axis, and the
// foreground voxels before and after. Exit status: 0 done, 2 bad input (unreadable mask, voxel
// values beyond uint8, unknown op, negative radius, output = input); no output is left then.

#include <chrono>
#include <filesystem>
#include <iostream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "image/components.h"
#include "image/image_io.h"
#include "image/morphology.h"
#include "image/threshold.h"
#include "cli.h"

using namespace proheart;

int main(int argc, char** argv) {
  cli::Tool tool{"image-morphology", "Binary erosion/dilation/opening/closing of a mask with a ball of radius in mm"};
  std::string in, out, op_name;
  double radius = -1;
  cli::MaskCleanup cleanup;
  int frame = -1;
  tool.input("input", in, "Input mask (nonzero = foreground; .nii, .nii.gz, .mhd, .mha, .h5) or DICOM folder");
  tool.output(out, "Output mask (uint8 0/1, same grid; format from the extension)");
  tool.frame(frame);
  tool.option("--op", op_name, "Operation")->required()->check(CLI::IsMember({"erode", "dilate", "open", "close"}));
  tool.option("-r,--radius", radius, "Ball radius (mm)")->required()->check(CLI::Range(0.0, 1e4));
  tool.mask_cleanup(cleanup);

  return tool.run(argc, argv, [&] {
    require_not_an_input(out, {in});
    const MorphologyOp op = parse_morphology_op(op_name);
    PROHEART_REQUIRE(std::isfinite(radius) && radius >= 0, "", "--radius",
                     "must be a finite distance >= 0 mm, got " << radius);
    const Mask3 mask = frame >= 0 ? read_image_frame<std::uint8_t>(in, frame) : read_image<std::uint8_t>(in);
    const Vec3i rv = ball_radius_voxels(mask.geometry(), radius);
    const auto t0 = std::chrono::steady_clock::now();
    Mask3 result = morphology(mask, op, radius);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (cleanup.keep_largest) result = keep_largest_component(result, cleanup.connectivity);
    if (cleanup.fill_holes) result = fill_holes(result, cleanup.connectivity);
    NiftiWriteOptions how_made;
    how_made.comment = tool.record().dump();
    write_image(result, out, how_made);
    std::cout << "image-morphology: " << op_name << " radius " << radius << " mm (" << rv.x() << "x"
              << rv.y() << "x" << rv.z() << " voxels): " << count_nonzero(mask) << " -> "
              << count_nonzero(result) << " of " << mask.size() << " voxels"
              << (cleanup.keep_largest ? ", largest component" : "") << (cleanup.fill_holes ? ", holes filled" : "") << " in "
              << seconds << " s -> " << out << '\n';
    return 0;
  });
}
