// image-morphology: binary erosion, dilation, opening or closing of a mask with a Euclidean ball
// whose radius is in mm (round in mm on anisotropic voxels), computed through the exact
// linear-time distance transform, so any radius costs about the same. Outside the grid counts as
// background (a mask touching the border erodes away from it; closing may reach beyond the grid
// and so always contains the mask). Optionally keeps the largest component and fills holes
// afterwards. The output is a uint8 0/1 mask on the input's grid.
//
// Sample runs:
//   image-morphology mask.nii.gz eroded.nii.gz --op erode --radius 3
//   image-morphology mask.nii.gz closed.nii.gz --op close --radius 5 --fill-holes
//   image-morphology mask.nii.gz opened.nii.gz --op open --radius 2 --keep-largest --connectivity 6
//   image-morphology labels_4d.nii.gz es_closed.nii.gz --op close --radius 3 --frame 6
//
// Prints one line: the operation, the radius in mm and in voxels along each axis, and the
// foreground voxels before and after. Exit status: 0 done, 2 bad input (unreadable mask, voxel
// values beyond uint8, unknown op, negative radius, output = input); no output is left then.

#include <CLI/CLI.hpp>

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
#include "tool_main.h"

using namespace proheart;

int main(int argc, char** argv) {
  CLI::App app{"Binary erosion/dilation/opening/closing of a mask with a ball of radius in mm",
               "image-morphology"};
  std::string in, out, op_name;
  double radius = -1;
  bool keep_largest = false, fill = false;
  int connectivity = 26, frame = -1;
  app.add_option("input", in, "Input mask (nonzero = foreground; .nii, .nii.gz, .mhd, .mha, .h5) or DICOM folder")
      ->required();
  app.add_option("--frame", frame, "Frame to read from a 4D image or DICOM folder (0-based; default: the image must be 3D)")->check(CLI::NonNegativeNumber);
  app.add_option("output", out, "Output mask (uint8 0/1, same grid; format from the extension)")->required();
  app.add_option("--op", op_name, "Operation")->required()->check(CLI::IsMember({"erode", "dilate", "open", "close"}));
  app.add_option("-r,--radius", radius, "Ball radius (mm, >= 0)")->required();
  app.add_flag("--keep-largest", keep_largest, "Afterwards keep only the largest connected component");
  app.add_flag("--fill-holes", fill, "Afterwards fill background regions not connected to the border");
  app.add_option("--connectivity", connectivity,
                 "Foreground connectivity for --keep-largest and --fill-holes (background: complementary)")
      ->capture_default_str()
      ->check(CLI::IsMember({6, 18, 26}));

  return tool_main(app, argc, argv, [&] {
    require_not_an_input(out, {in});
    const MorphologyOp op = parse_morphology_op(op_name);
    PROHEART_REQUIRE(std::isfinite(radius) && radius >= 0, "", "--radius",
                     "must be a finite distance >= 0 mm, got " << radius);
    PROHEART_DEBUG("image-morphology: input " << in << ", output " << out << ", op " << op_name << ", radius "
                                              << radius << " mm, keep-largest " << keep_largest
                                              << ", fill-holes " << fill << ", connectivity " << connectivity
                                              << ", frame " << frame);
    const Mask3 mask = frame >= 0 ? read_image_frame<std::uint8_t>(in, frame) : read_image<std::uint8_t>(in);
    const Vec3i rv = ball_radius_voxels(mask.geometry(), radius);
    const auto t0 = std::chrono::steady_clock::now();
    Mask3 result = morphology(mask, op, radius);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (keep_largest) result = keep_largest_component(result, connectivity);
    if (fill) result = fill_holes(result, connectivity);
    write_image(result, out);
    std::cout << "image-morphology: " << op_name << " radius " << radius << " mm (" << rv.x() << "x"
              << rv.y() << "x" << rv.z() << " voxels): " << count_nonzero(mask) << " -> "
              << count_nonzero(result) << " of " << mask.size() << " voxels"
              << (keep_largest ? ", largest component" : "") << (fill ? ", holes filled" : "") << " in "
              << seconds << " s -> " << out << '\n';
    return 0;
  });
}
