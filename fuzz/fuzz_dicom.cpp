// DICOM: a folder holding one file of the fuzzed bytes, read as a cine series (GDCM).
#include "fuzz_support.h"
#include "image/image_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto dir = proheart::fuzz::scratch() / "dicom";
  std::filesystem::create_directories(dir);
  proheart::fuzz::write_input(data, size, "dicom/IM0001.dcm");
  return proheart::fuzz::expect_input_error_only([&] { (void)proheart::read_dicom_series(dir); });
}
