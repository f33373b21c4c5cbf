// Image readers: one target per format, chosen at build time by PROHEART_FUZZ_EXT (".nii",
// ".mha", ".h5"): the header reader, then the voxels converted to float, as the tools read them.
#include "fuzz_support.h"
#include "image/image_io.h"

namespace {
auto read_any_image(const std::filesystem::path& p) {
  (void)proheart::read_image_info(p);
  return proheart::read_sequence(p);
}
}  // namespace

PROHEART_FUZZ_FILE_READER(PROHEART_FUZZ_EXT, read_any_image)
