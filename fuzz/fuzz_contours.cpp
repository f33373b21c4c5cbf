// Sunnybrook contour text: the fuzzed bytes parsed as a contour file, and the points rasterised
// on a 64 x 64 slice (lib/image/contours.h).
#include <string_view>

#include "fuzz_support.h"
#include "image/contours.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  return proheart::fuzz::expect_input_error_only([&] {
    const auto points = proheart::parse_contour_points(text, "IM-0001-0001-icontour-manual.txt");
    (void)proheart::rasterise_polygon(points, 64, 64);
  });
}
