// Tests of terrain::Plane (engine/terrain/plane.hpp): its normal, ascent and heights.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/terrain/plane.hpp"

namespace roverlab::terrain {
namespace {

// Round-off of one sin/cos product [-]: a few ulp of 1.
constexpr double kRoundOff = 1e-15;

TEST(TerrainPlane, LevelPlaneIsWorldAxes) {
  const Plane plane{};
  double n[3];
  double a[3];
  plane.normal(n);
  plane.ascent(a);
  EXPECT_EQ(n[0], 0.0);  // -sin(0) cos(0) is -0.0, equal to 0.0
  EXPECT_EQ(n[1], 0.0);
  EXPECT_EQ(n[2], 1.0);
  EXPECT_EQ(a[0], 1.0);
  EXPECT_EQ(a[1], 0.0);
  EXPECT_EQ(a[2], 0.0);
  const double p[3] = {3.0, -2.0, 0.7};
  EXPECT_EQ(plane.height_above(p), 0.7);
}

TEST(TerrainPlane, SlopeThirtyHeadingFortyFiveMatchesHandValues) {
  // slope 30 deg, ascent towards world (+x, +y) at 45 deg: sin 30 = 1/2, cos 30 = sqrt(3)/2.
  const Plane plane{std::numbers::pi / 6.0, std::numbers::pi / 4.0};
  const double half_sqrt2 = std::sqrt(2.0) / 2.0;
  const double half_sqrt3 = std::sqrt(3.0) / 2.0;
  double n[3];
  double a[3];
  plane.normal(n);
  plane.ascent(a);
  EXPECT_NEAR(n[0], -0.5 * half_sqrt2, kRoundOff);
  EXPECT_NEAR(n[1], -0.5 * half_sqrt2, kRoundOff);
  EXPECT_NEAR(n[2], half_sqrt3, kRoundOff);
  EXPECT_NEAR(a[0], half_sqrt3 * half_sqrt2, kRoundOff);
  EXPECT_NEAR(a[1], half_sqrt3 * half_sqrt2, kRoundOff);
  EXPECT_NEAR(a[2], 0.5, kRoundOff);
  // Normal and ascent are orthonormal.
  EXPECT_NEAR(n[0] * a[0] + n[1] * a[1] + n[2] * a[2], 0.0, kRoundOff);
  EXPECT_NEAR(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0, kRoundOff);
  // A point 1 m up the slope and 0.2 m above it along the normal.
  const double p[3] = {a[0] + 0.2 * n[0], a[1] + 0.2 * n[1], a[2] + 0.2 * n[2]};
  EXPECT_NEAR(plane.height_above(p), 0.2, 4 * kRoundOff);
  // The world origin is on the plane; world (0, 0, 1) is cos(30 deg) above it.
  const double up[3] = {0.0, 0.0, 1.0};
  EXPECT_NEAR(plane.height_above(up), half_sqrt3, kRoundOff);
}

}  // namespace
}  // namespace roverlab::terrain
