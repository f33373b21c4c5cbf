// The HDF5 files proheart writes: a heart model and a time series (PROHEART_FUZZ_KIND 0 / 1).
#include "fuzz_support.h"
#include "io/heart_model_io.h"
#include "io/time_series.h"

namespace {
auto read_h5(const std::filesystem::path& p) {
#if PROHEART_FUZZ_KIND == 0
  return proheart::read_heart_model(p);
#else
  return proheart::read_time_series(p);
#endif
}
}  // namespace

PROHEART_FUZZ_FILE_READER(".h5", read_h5)
