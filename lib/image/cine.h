#pragma once
// A cine sequence is one cardiac cycle sampled at trigger times; it repeats. Segmentation starts
// at end-diastole, which a scanner's first phase need not be: the Sunnybrook cines' experts mark
// ED at the last phase (trigger ~886 ms), just before the next R wave. start_cycle_at turns the
// cycle so that a chosen frame comes first, keeping each frame's place in the cycle.

#include <string>
#include <vector>

#include "image/image3.h"

namespace proheart {

/// The period of a cine's cycle (ms): the last time plus the median interval between frames
/// (a cine samples one beat and stops one interval before the next R wave). Needs >= 2 frames.
double cine_period_ms(const std::vector<double>& times_ms);

/// The sequence turned so that frame `first` (0-based) comes first: frame k of the result is
/// frame (first + k) mod n of `seq`, at time t[(first + k) mod n] - t[first], plus period_ms for
/// the frames that wrapped past the end. `source` (if given) receives each result frame's index
/// in `seq`. Throws InputError (field "first frame" / "period") when first is out of range or the
/// period does not exceed the span of the times.
Sequence4 start_cycle_at(const Sequence4& seq, int first, double period_ms, std::vector<int>* source = nullptr,
                         const std::string& where = "sequence");

}  // namespace proheart
