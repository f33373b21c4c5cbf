// MetaImage (.mhd + data file, .mha): not implemented yet.
#include "core/error.h"
#include "image/image_io_internal.h"

namespace proheart::detail {
RawVolume read_metaimage(const std::filesystem::path& path, bool) {
  throw InputError(path.string(), "extension", "MetaImage reading is not implemented yet");
}
void write_metaimage(const VolumeToWrite&, const std::filesystem::path& path) {
  throw InputError(path.string(), "extension", "MetaImage writing is not implemented yet");
}
}  // namespace proheart::detail
