// image-threshold: a binary mask (uint8, 0/1) from a 3D image, by a fixed threshold, a range of
// values or Otsu's automatic threshold; optionally only the largest connected component and with
// its holes filled. The mask is written on the input's grid (same dims and affine), so it
// overlays the image in ParaView and 3D Slicer.
//
// Sample runs:
//   image-threshold sample_data/static/image.nii.gz -o mask.nii.gz --otsu
//   image-threshold sample_data/static/image.nii.gz -o mask.nii.gz --value 150 --fill-holes
//   image-threshold sample_data/static/labels.nii.gz -o lv.nii.gz --range 2 2 --keep-all
//   image-threshold sample_data/static/image.nii.gz -o body.nii.gz --otsu --bins 512 --connectivity 26
//   image-threshold sample_data/cine/image.nii.gz -o es_mask.nii.gz --otsu --frame 4
//   image-threshold cine_dicom/ -o ed_mask.nii.gz --otsu --frame 19   (not run: a DICOM cine folder, frame 19)
//
// Prints one line: the method and threshold, the voxels in the image and in the mask, and what
// the component steps did. Exit status: 0 done, 2 bad input (unreadable image, no or several
// methods, lo > hi, an image with one value for Otsu, output = input); no output is left then.

#include <filesystem>
#include <iostream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "image/components.h"
#include "image/image_io.h"
#include "image/threshold.h"
#include "cli.h"

namespace fs = std::filesystem;
using namespace proheart;

namespace {

struct Options {
  std::string in, out;
  std::vector<double> value, range;
  bool otsu = false;
  int bins = 256;
  cli::MaskCleanup cleanup;
  int frame = -1;  ///< frame of a 4D input; -1: the input must be 3D
};

template <class T>
Image3<T> read_input(const Options& o) {
  return o.frame >= 0 ? read_image_frame<T>(o.in, o.frame) : read_image<T>(o.in);
}

/// Thresholds an image of voxel type T; returns the mask and describes the method in `how`.
template <class T>
Mask3 threshold(const Image3<T>& img, const Options& o, std::ostringstream& how) {
  if (o.otsu) {
    OtsuParams p;
    p.bins = o.bins;
    OtsuResult r = threshold_otsu(img, p);
    how << "otsu threshold " << r.threshold << " (separability " << r.separability << ")";
    return std::move(r.mask);
  }
  if (!o.range.empty()) {
    how << "range [" << o.range[0] << ", " << o.range[1] << "]";
    return threshold_range(img, o.range[0], o.range[1]);
  }
  how << "threshold >= " << o.value[0];
  return threshold_value(img, o.value[0]);
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool{"image-threshold",
                 "Binary mask (0/1, uint8) of a 3D image by threshold, range or Otsu, cleaned to its largest "
                 "component (holes filled on request)"};
  Options o;
  tool.input("input", o.in, "Input 3D image (.nii, .nii.gz, .mhd, .mha, .h5) or DICOM folder");
  tool.output(o.out, "Output mask (uint8 0/1, same grid; format from the extension)");
  tool.frame(o.frame);
  auto* value = tool.option("--value", o.value, "Mask = voxels >= T")->expected(1);
  auto* range = tool.option("--range", o.range, "Mask = voxels with LO <= value <= HI")->expected(2);
  auto* otsu = tool.flag("--otsu", o.otsu, "Mask = voxels >= Otsu's threshold");
  value->excludes(range)->excludes(otsu);
  range->excludes(otsu);
  tool.option("--bins", o.bins, "Histogram bins for --otsu (integer images with a smaller range use one bin per value)")
      ->check(CLI::Range(2, 1 << 20));
  tool.mask_cleanup(o.cleanup);

  return tool.run(argc, argv, [&] {
    PROHEART_REQUIRE(o.value.size() + o.range.size() / 2 + (o.otsu ? 1 : 0) == 1, "",
                     "--value/--range/--otsu", "give exactly one of --value T, --range LO HI, --otsu");
    require_not_an_input(o.out, {o.in});
    const ImageInfo info = read_image_info(o.in);
    std::ostringstream how;
    Mask3 mask;
    const bool integer = info.stored_type == VoxelType::u8 || info.stored_type == VoxelType::i16 ||
                         info.stored_type == VoxelType::u16 || info.stored_type == VoxelType::i32;
    try {
      if (integer)
        mask = threshold(read_input<std::int32_t>(o), o, how);
      else
        mask = threshold(read_input<double>(o), o, how);
    } catch (const InputError& e) {
      // Name the file for errors of the operation itself (the readers already name theirs).
      if (!e.file().empty()) throw;
      throw InputError(o.in, "", e.what());  // e.what() already starts with the field
    }
    const std::size_t thresholded = count_nonzero(mask);
    std::ostringstream post;
    if (o.cleanup.keep_largest) {
      const Components c = connected_components(mask, o.cleanup.connectivity);
      mask = keep_largest_component(mask, o.cleanup.connectivity);
      post << ", largest of " << c.count << " components (" << o.cleanup.connectivity << "-connected)";
    }
    if (o.cleanup.fill_holes) {
      const std::size_t before = count_nonzero(mask);
      mask = fill_holes(mask, o.cleanup.connectivity);
      post << ", " << count_nonzero(mask) - before << " hole voxels filled";
    }
    NiftiWriteOptions how_made;
    how_made.comment = tool.record().dump();  // NIfTI outputs say how they were made
    write_image(mask, o.out, how_made);
    std::cout << "image-threshold: " << how.str() << ": " << thresholded << " of " << mask.size()
              << " voxels" << post.str() << " -> " << count_nonzero(mask) << " voxels in " << o.out << '\n';
    return 0;
  });
}
