#pragma once
// A loop over independent items split across the machine's cores: body(i) for every i in
// [0, n), each thread taking one contiguous block. The result does not depend on the number of
// threads as long as body(i) writes only what belongs to item i (no shared sums), which is the
// only way it may be used. body must not throw.

#include <algorithm>
#include <cstdint>
#include <thread>
#include <vector>

namespace proheart {

template <class Body>
void parallel_for(std::int64_t n, Body&& body, unsigned max_threads = 8) {
  if (n <= 0) return;
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  // Below a few thousand cheap items a thread costs more than it saves.
  const auto nt = static_cast<unsigned>(std::clamp<std::int64_t>(n / 2048, 1, std::min(hw, max_threads)));
  if (nt == 1) {
    for (std::int64_t i = 0; i < n; ++i) body(i);
    return;
  }
  auto block = [&](unsigned t) {
    const std::int64_t lo = n * t / nt, hi = n * (t + 1) / nt;
    for (std::int64_t i = lo; i < hi; ++i) body(i);
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < nt; ++t) pool.emplace_back(block, t);
  block(0);
  for (auto& th : pool) th.join();
}

}  // namespace proheart
