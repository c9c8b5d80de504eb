// The diagnosis self-test: on synthetic data with one effect withheld, the
// right effect in >= 90 % of runs, held-out shrink >= 50 % when right, and the no-effect
// control answered "none" in >= 90 % of runs. The full matrix runs here (label validation);
// `roverlab diagnose --selftest` prints the same matrix.
#include <gtest/gtest.h>

#include <iostream>

#include "diagnose/selftest.hpp"

namespace roverlab::diagnose {
namespace {

TEST(DiagnosisSelftest, ConfusionMatrixMeetsTargets) {
  const SelftestResult result = run_selftest(SelftestOptions{});
  std::cout << selftest_markdown(result);
  EXPECT_GE(result.right_rate, 0.9);
  EXPECT_GE(result.control_none_rate, 0.9);
  EXPECT_GE(result.min_shrink_when_right, 0.5);
}

}  // namespace
}  // namespace roverlab::diagnose
