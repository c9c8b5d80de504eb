// Tests of the merged topology and combined mass properties (engine/rover/topology.hpp):
// combine_mass against hand calculations (two point masses, a point mass and a rod, the
// parallel-axis theorem), mass conservation, the axial split; which chassis bodies ride on
// which ODE body with reduced wheels and braked joints; reflected rotor inertias.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <string>
#include <vector>

#include "engine/rover/builtin_designs.hpp"
#include "engine/rover/topology.hpp"

namespace roverlab::rover {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// Hand calculations in exact binary fractions and a few operations: round-off of a few ulps.
constexpr double kHandTolerance = 1.0e-12;

MassPart point(double mass_kg, const Vector3d& at_m) { return {mass_kg, at_m, Matrix3d::Zero()}; }

TEST(CombineMass, TwoPointMassesMakeADumbbell) {
  // 1 kg at x = 0 and 3 kg at x = 2 m: m = 4 kg, c = 1.5 m; about c the moments are
  // I_yy = I_zz = 1 * 1.5^2 + 3 * 0.5^2 = 3 kg m^2, I_xx = 0, no products.
  const MassPart merged = combine_mass({point(1.0, Vector3d::Zero()), point(3.0, Vector3d(2.0, 0.0, 0.0))});
  EXPECT_DOUBLE_EQ(merged.mass_kg, 4.0);
  EXPECT_NEAR((merged.com_m - Vector3d(1.5, 0.0, 0.0)).norm(), 0.0, kHandTolerance);
  Matrix3d expected = Matrix3d::Zero();
  expected(1, 1) = expected(2, 2) = 3.0;
  EXPECT_NEAR((merged.inertia_kg_m2 - expected).norm(), 0.0, kHandTolerance);
}

TEST(CombineMass, RodAndPointMassFollowTheParallelAxisTheorem) {
  // A uniform rod of 2 kg and length 1 m along z about its own centre at the origin
  // (I_xx = I_yy = m L^2 / 12), and 1 kg at (0, 0.6, 0). Combined: m = 3 kg, c = (0, 0.2, 0);
  // I_xx = 2/12 + 2 * 0.2^2 + 1 * 0.4^2 = 1/6 + 0.08 + 0.16, I_yy = 2/12 (both on the y axis),
  // I_zz = 2 * 0.2^2 + 1 * 0.4^2 = 0.24.
  MassPart rod{2.0, Vector3d::Zero(), Matrix3d::Zero()};
  rod.inertia_kg_m2(0, 0) = rod.inertia_kg_m2(1, 1) = 2.0 / 12.0;
  const MassPart merged = combine_mass({rod, point(1.0, Vector3d(0.0, 0.6, 0.0))});
  EXPECT_DOUBLE_EQ(merged.mass_kg, 3.0);
  EXPECT_NEAR((merged.com_m - Vector3d(0.0, 0.2, 0.0)).norm(), 0.0, kHandTolerance);
  EXPECT_NEAR(merged.inertia_kg_m2(0, 0), 1.0 / 6.0 + 0.08 + 0.16, kHandTolerance);
  EXPECT_NEAR(merged.inertia_kg_m2(1, 1), 1.0 / 6.0, kHandTolerance);
  EXPECT_NEAR(merged.inertia_kg_m2(2, 2), 0.24, kHandTolerance);
  EXPECT_NEAR(merged.inertia_kg_m2(0, 1), 0.0, kHandTolerance);
}

TEST(CombineMass, OffAxisPartsGiveTheProductsOfInertia) {
  // Products of inertia as tensor entries: I_xy = -sum m x y about the COM. Two 1 kg points at
  // (1, 1, 0) and (-1, -1, 0): c = 0, I_xy = -(1 + 1) = -2, I_xx = I_yy = 2, I_zz = 4.
  const MassPart merged =
      combine_mass({point(1.0, Vector3d(1.0, 1.0, 0.0)), point(1.0, Vector3d(-1.0, -1.0, 0.0))});
  EXPECT_NEAR(merged.com_m.norm(), 0.0, kHandTolerance);
  EXPECT_NEAR(merged.inertia_kg_m2(0, 1), -2.0, kHandTolerance);
  EXPECT_NEAR(merged.inertia_kg_m2(1, 0), -2.0, kHandTolerance);
  EXPECT_NEAR(merged.inertia_kg_m2(0, 0), 2.0, kHandTolerance);
  EXPECT_NEAR(merged.inertia_kg_m2(2, 2), 4.0, kHandTolerance);
}

TEST(CombineMass, OnePartIsItself) {
  MassPart body{5.0, Vector3d(0.1, -0.2, 0.3), Matrix3d::Identity() * 0.7};
  body.inertia_kg_m2(0, 2) = body.inertia_kg_m2(2, 0) = 0.05;
  const MassPart merged = combine_mass({body});
  EXPECT_EQ(merged.mass_kg, body.mass_kg);
  EXPECT_NEAR((merged.com_m - body.com_m).norm(), 0.0, kHandTolerance);
  EXPECT_NEAR((merged.inertia_kg_m2 - body.inertia_kg_m2).norm(), 0.0, kHandTolerance);
}

TEST(SplitAxialInertia, LeavesTheTransverseMoments) {
  // A disc about y: I_yy = 0.02 axial, 0.01 transverse; the rest has no moment about y.
  Matrix3d disc = Matrix3d::Zero();
  disc(0, 0) = disc(2, 2) = 0.01;
  disc(1, 1) = 0.02;
  const AxialSplit split = split_axial_inertia(disc, Vector3d::UnitY());
  EXPECT_DOUBLE_EQ(split.axial_kg_m2, 0.02);
  EXPECT_DOUBLE_EQ(split.rest_kg_m2(1, 1), 0.0);
  EXPECT_DOUBLE_EQ(split.rest_kg_m2(0, 0), 0.01);
  EXPECT_DOUBLE_EQ(split.rest_kg_m2(2, 2), 0.01);
}

// Every chassis body is carried by exactly one ODE body, and the parts lists partition them.
void expect_partition(const ChassisSpec& chassis, const RoverTopology& t) {
  std::vector<int> seen(chassis.bodies.size(), 0);
  for (std::size_t b = 0; b < chassis.bodies.size(); ++b) {
    const int h = t.host[b];
    ASSERT_GE(h, 0);
    EXPECT_EQ(t.host[static_cast<std::size_t>(h)], h) << chassis.bodies[b].name;
    for (int p : t.parts[b]) {
      ++seen[static_cast<std::size_t>(p)];
      EXPECT_EQ(t.host[static_cast<std::size_t>(p)], static_cast<int>(b));
    }
  }
  for (std::size_t b = 0; b < chassis.bodies.size(); ++b) EXPECT_EQ(seen[b], 1) << chassis.bodies[b].name;
}

TEST(MergeTopology, ReferenceModelKeepsEveryBody) {
  const ChassisSpec c = exomars_triple_bogie();
  const RoverTopology t = merge_topology(c, false, {});
  expect_partition(c, t);
  for (std::size_t b = 0; b < c.bodies.size(); ++b) EXPECT_EQ(t.host[b], static_cast<int>(b));
  for (char r : t.reduced) EXPECT_EQ(r, 0);
}

TEST(MergeTopology, ReducedWheelsRideOnTheirCarriers) {
  const ChassisSpec c = exomars_triple_bogie();
  const RoverTopology t = merge_topology(c, true, {});
  expect_partition(c, t);
  for (std::size_t w = 0; w < c.wheels.size(); ++w) {
    ASSERT_TRUE(t.reduced[w]) << c.wheels[w].name;
    const JointSpec& drive = c.joints[static_cast<std::size_t>(t.wheel_joint[w])];
    EXPECT_EQ(t.host[static_cast<std::size_t>(t.wheel_body[w])], c.body_index(drive.parent));
    EXPECT_EQ(t.spin_of_body[static_cast<std::size_t>(t.wheel_body[w])], static_cast<int>(w));
    EXPECT_EQ(t.spin_of_joint[static_cast<std::size_t>(t.wheel_joint[w])], static_cast<int>(w));
  }
}

TEST(MergeTopology, BrakedJointsMergeTransitively) {
  // Braking every steering and walking joint of the ExoMars corners puts leg, bracket and wheel
  // on the body carrying the walking joint's parent.
  const ChassisSpec c = exomars_triple_bogie();
  std::vector<std::string> braked;
  for (const JointSpec& j : c.joints) {
    if (j.type == JointType::actuated_revolute && j.role != JointRole::drive) braked.push_back(j.name);
  }
  ASSERT_FALSE(braked.empty());
  const RoverTopology t = merge_topology(c, true, braked);
  expect_partition(c, t);
  for (const std::string& name : braked) {
    const JointSpec& j = c.joints[static_cast<std::size_t>(c.joint_index(name))];
    EXPECT_TRUE(t.rigid[static_cast<std::size_t>(c.joint_index(name))]);
    EXPECT_EQ(t.host[static_cast<std::size_t>(c.body_index(j.child))],
              t.host[static_cast<std::size_t>(c.body_index(j.parent))])
        << name;
  }
  // Every wheel's carrier is an ODE body of its own, and the combined masses conserve the total.
  double total_kg = 0.0;
  for (std::size_t b = 0; b < c.bodies.size(); ++b) {
    for (int p : t.parts[b]) total_kg += c.bodies[static_cast<std::size_t>(p)].mass_kg;
  }
  EXPECT_NEAR(total_kg, c.total_mass_kg(), kHandTolerance * c.total_mass_kg());
  for (int carrier : t.wheel_carrier) {
    EXPECT_EQ(t.host[static_cast<std::size_t>(carrier)], carrier);
  }
}

TEST(CanReduceWheel, RefusesAnUnbalancedWheel) {
  ChassisSpec c = exomars_triple_bogie();
  ASSERT_TRUE(can_reduce_wheel(c, 0));
  BodySpec& wheel = c.bodies[static_cast<std::size_t>(c.body_index(c.wheels[0].body))];
  wheel.com_m.x += 0.01;  // COM 1 cm off the axle
  EXPECT_FALSE(can_reduce_wheel(c, 0));
}

TEST(ReflectedRotorInertia, IsNSquaredJrAboutTheAxis) {
  ChassisSpec c = exomars_triple_bogie();
  const RoverTopology full = merge_topology(c, false, {});
  const std::vector<Matrix3d> reflected = reflected_rotor_inertias(c, full);
  const JointSpec& drive = c.joints[static_cast<std::size_t>(full.wheel_joint[0])];
  const double expected = drive.motor.gear_ratio * drive.motor.gear_ratio * drive.motor.rotor_inertia_kg_m2;
  const Matrix3d& wheel = reflected[static_cast<std::size_t>(full.wheel_body[0])];
  EXPECT_NEAR(wheel.trace(), expected, kHandTolerance * expected);
  EXPECT_DOUBLE_EQ(reflected_spin_inertia_kg_m2(drive), expected);
  // A reduced wheel's rotor is part of its spin inertia, not of the body's tensor.
  const RoverTopology reduced = merge_topology(c, true, {});
  EXPECT_EQ(reflected_rotor_inertias(c, reduced)[static_cast<std::size_t>(reduced.wheel_body[0])].norm(), 0.0);
}

}  // namespace
}  // namespace roverlab::rover
