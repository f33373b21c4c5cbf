// HDF5 image and sequence datasets: not implemented yet (waits for lib/core/hdf5.h).
#include "core/error.h"
#include "image/image_io_internal.h"

namespace proheart::detail {
RawVolume read_hdf5_image(const std::filesystem::path& path, bool) {
  throw InputError(path.string(), "extension", "HDF5 image reading is not implemented yet");
}
void write_hdf5_image(const VolumeToWrite&, const std::filesystem::path& path) {
  throw InputError(path.string(), "extension", "HDF5 image writing is not implemented yet");
}
}  // namespace proheart::detail
