#pragma once
// The phantom the phantom tests tilt: centre off the origin, long axis and RV direction oblique
// to the image axes.

#include "phantom/phantom.h"

namespace proheart::test {

inline PhantomParams oblique_params() {
  PhantomParams p;
  p.center_mm = {12.5, -40, 33};
  p.long_axis = {0.3, -0.5, 0.8};
  p.rv_direction = {1, 1, 0.2};
  return p;
}

}  // namespace proheart::test
