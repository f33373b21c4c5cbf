// Turning a cine's cycle to start at its ED frame (image/cine.h).

#include <gtest/gtest.h>

#include "core/error.h"
#include "image/cine.h"

namespace proheart {
namespace {

// Frame k holds the constant value k, so a frame's identity survives the turn.
Sequence4 cine(const std::vector<double>& times) {
  Sequence4 s;
  ImageGeometry g;
  g.dims = Vec3i(2, 2, 2);
  for (std::size_t k = 0; k < times.size(); ++k) {
    Image3<float> f(g);
    for (std::size_t i = 0; i < f.size(); ++i) f[i] = static_cast<float>(k);
    s.frames.push_back(f);
  }
  s.times_ms = times;
  return s;
}

}  // namespace

TEST(Cine, PeriodIsTheLastTimePlusTheMedianInterval) {
  // Sunnybrook-like trigger times: 0, 46, 93, ... and one late frame.
  EXPECT_DOUBLE_EQ(cine_period_ms({0, 46, 92, 138}), 138 + 46);
  EXPECT_DOUBLE_EQ(cine_period_ms({10, 56, 103, 150, 190}), 180 + 46.5);  // intervals 46 47 47 40
  EXPECT_THROW(cine_period_ms({5}), InputError);
}

TEST(Cine, StartingAtTheLastFrameWrapsTheOthersOneCycleLater) {
  const Sequence4 s = cine({0, 46, 92, 138, 184});
  std::vector<int> source;
  const Sequence4 r = start_cycle_at(s, 4, 230, &source);
  ASSERT_EQ(r.size(), 5u);
  const std::vector<double> t = {0, 46, 92, 138, 184};  // 184 -> 0, 0 -> 230 - 184, ...
  const std::vector<int> src = {4, 0, 1, 2, 3};
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_DOUBLE_EQ(r.times_ms[k], t[k]) << k;
    EXPECT_EQ(source[k], src[k]);
    EXPECT_EQ(r.frames[k][0], static_cast<float>(src[k]));
  }
  // Frame 0 first: the sequence itself.
  const Sequence4 same = start_cycle_at(s, 0, 230, &source);
  EXPECT_EQ(same.times_ms, s.times_ms);
  EXPECT_EQ(source, (std::vector<int>{0, 1, 2, 3, 4}));
}

TEST(Cine, AFrameOutsideTheSequenceOrAPeriodShorterThanItIsAnInputError) {
  const Sequence4 s = cine({0, 46, 92});
  EXPECT_THROW(start_cycle_at(s, 3, 138), InputError);
  EXPECT_THROW(start_cycle_at(s, -1, 138), InputError);
  EXPECT_THROW(start_cycle_at(s, 1, 92), InputError);  // the period must exceed the span
}

}  // namespace proheart
