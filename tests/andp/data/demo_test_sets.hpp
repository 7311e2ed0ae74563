#pragma once
// Demo sets built in code, for the tests of the demo CSV file and of velocity estimation.
#include <string>

#include "andp/data/demonstrations.hpp"

namespace andp::test {

// One demo (id 7) of states `x` at times `t`; state names s0, s1, ...; source "test".
inline DemoSet single_demo(const Vec& t, const Mat& x) {
  DemoSet set;
  for (int r = 0; r < x.rows(); ++r) set.state_names.push_back("s" + std::to_string(r));
  set.source = "test";
  Demonstration d;
  d.id = 7;
  d.t = t;
  d.x = x;
  set.demos.push_back(d);
  return set;
}

}  // namespace andp::test
