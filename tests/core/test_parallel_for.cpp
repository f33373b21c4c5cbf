#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <vector>

#include "core/parallel_for.h"

namespace proheart {
namespace {

// Every item is visited exactly once, whatever the count and the thread cap (below, at and
// above the size where threads start, and not a multiple of the thread count).
TEST(ParallelFor, VisitsEveryItemOnce) {
  for (std::int64_t n : {0, 1, 2047, 4096, 100003})
    for (unsigned threads : {1u, 2u, 3u, 8u}) {
      std::vector<std::atomic<int>> seen(static_cast<std::size_t>(n));
      parallel_for(n, [&](std::int64_t i) { seen[static_cast<std::size_t>(i)].fetch_add(1); }, threads);
      std::int64_t once = 0;
      for (const auto& s : seen) once += s.load() == 1;
      EXPECT_EQ(once, n) << n << " items, " << threads << " threads";
    }
}

}  // namespace
}  // namespace proheart
