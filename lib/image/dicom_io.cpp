// DICOM series through GDCM: not implemented yet.
#include "core/error.h"
#include "image/image_io.h"

namespace proheart {
Sequence4 read_dicom_series(const std::filesystem::path& folder) {
  throw InputError(folder.string(), "folder", "DICOM reading is not implemented yet");
}
}  // namespace proheart
