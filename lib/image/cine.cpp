#include "image/cine.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace proheart {

double cine_period_ms(const std::vector<double>& t) {
  PROHEART_REQUIRE(t.size() >= 2, "", "frames", "a cycle needs at least 2 frames, got " << t.size());
  std::vector<double> d;
  for (std::size_t k = 1; k < t.size(); ++k) d.push_back(t[k] - t[k - 1]);
  std::sort(d.begin(), d.end());
  const std::size_t m = d.size() / 2;
  const double median = d.size() % 2 ? d[m] : 0.5 * (d[m - 1] + d[m]);
  return t.back() - t.front() + median;
}

Sequence4 start_cycle_at(const Sequence4& seq, int first, double period_ms, std::vector<int>* source,
                         const std::string& where) {
  const int n = static_cast<int>(seq.size());
  PROHEART_REQUIRE(first >= 0 && first < n, where, "first frame",
                   "frame " << first << " is outside the sequence's " << n << " frames (0-based)");
  PROHEART_REQUIRE(seq.times_ms.size() == seq.frames.size(), where, "times",
                   seq.times_ms.size() << " times for " << n << " frames");
  const double span = seq.times_ms.back() - seq.times_ms.front();
  PROHEART_REQUIRE(std::isfinite(period_ms) && period_ms > span, where, "period",
                   "the cycle period " << period_ms << " ms must exceed the frames' span " << span << " ms");
  Sequence4 out;
  if (source) source->clear();
  for (int k = 0; k < n; ++k) {
    const int s = (first + k) % n;
    out.frames.push_back(seq.frames[static_cast<std::size_t>(s)]);
    out.times_ms.push_back(seq.times_ms[static_cast<std::size_t>(s)] - seq.times_ms[static_cast<std::size_t>(first)] +
                           (s < first ? period_ms : 0.0));
    if (source) source->push_back(s);
  }
  return out;
}

}  // namespace proheart
