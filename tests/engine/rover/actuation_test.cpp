// Tests of the actuators of the ODE rover (actuator.hpp; MotorSpec in chassis.hpp).
//
//  - ImplicitPiMatchesItsTorque: in free fall without gravity (no soil contact), the shaft work
//    integral tau w dt reported by the actuators equals the kinetic energy the rover gained
//    (the only forces doing work are the motors): checks that the torque recovered from the
//    motor row, clamp(Kp (v_set - w)), is the torque ODE applied.
//  - SpeedLoopReachesItsSetPoint: the PI loop drives a free wheel to its rate with no steady
//    error (integral action), torque bounded by the rating.
//  - VoltageLimitCapsTheSpeed: a set-point above the no-load speed V / (k_t N) ends at or below
//    it; electrical power >= shaft power whenever the motor drives.
//  - PositionLoopTracksAWalkingTarget: a walking joint commanded to 20 deg reaches it.
//  - BrakedWheelHoldsPosition: a speed set-point of 0 with integral action holds the wheel
//    angle under a load torque (PI on rate = PD on angle).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <iostream>
#include <numbers>

#include "engine/rover/builtin_designs.hpp"
#include "engine/rover/ode_rover.hpp"
#include "engine/terramechanics/builtin_soils.hpp"

namespace roverlab::rover {
namespace {

namespace tm = roverlab::terramechanics;

tm::SoilParameters soil() { return tm::find_builtin_soil("mit_dry_sand_tuned")->parameters; }

RoverSettings weightless() {
  RoverSettings s{};
  s.gravity_m_s2 = 0.0;
  return s;
}

RoverPlacement in_the_air() {
  RoverPlacement p{};
  p.clearance_m = 1.0;
  return p;
}

double kinetic_energy_J(const OdeRover& rover) {
  const RoverState s = rover.state();
  double e = 0.0;
  const ChassisSpec& c = rover.chassis();
  for (std::size_t i = 0; i < s.bodies.size(); ++i) {
    const BodyState& b = s.bodies[i];
    const BodySpec& spec = c.bodies[i];
    const Eigen::Vector3d v(b.com_velocity_m_s.x, b.com_velocity_m_s.y, b.com_velocity_m_s.z);
    const Eigen::Vector3d w(b.angular_velocity_rad_s.x, b.angular_velocity_rad_s.y,
                            b.angular_velocity_rad_s.z);
    const Eigen::Quaterniond q_world(b.orientation.w, b.orientation.x, b.orientation.y,
                                     b.orientation.z);
    Eigen::Matrix3d inertia_body;
    inertia_body << spec.inertia.xx_kg_m2, spec.inertia.xy_kg_m2, spec.inertia.xz_kg_m2,
        spec.inertia.xy_kg_m2, spec.inertia.yy_kg_m2, spec.inertia.yz_kg_m2,
        spec.inertia.xz_kg_m2, spec.inertia.yz_kg_m2, spec.inertia.zz_kg_m2;
    const Eigen::Matrix3d r = q_world.toRotationMatrix();
    const Eigen::Matrix3d inertia_world = r * inertia_body * r.transpose();
    e += 0.5 * spec.mass_kg * v.squaredNorm() + 0.5 * w.dot(inertia_world * w);
  }
  return e;
}

TEST(Actuation, ImplicitPiMatchesItsTorque) {
  // Rotor inertia 0: the kinetic energy below is that of the bodies as specified (the reflected
  // rotor inertia N^2 J_r would add to the child bodies' spin).
  ChassisSpec chassis = exoter();
  for (JointSpec& j : chassis.joints) j.motor.rotor_inertia_kg_m2 = 0.0;
  OdeRover rover(chassis, soil(), tm::EffectSet{}, terrain::Plane{}, weightless(), in_the_air());
  rover.set_role_velocity(JointRole::drive, 3.0);
  rover.set_joint_position(rover.chassis().joint_index("walk_front_left"), 0.3);
  for (int k = 0; k < 1500; ++k) ASSERT_EQ(rover.step(), RoverStatus::ok);
  const double ke = kinetic_energy_J(rover);
  const double work = rover.shaft_work_J();
  std::cout << "[actuation] kinetic energy " << ke << " J, shaft work " << work << " J\n";
  ASSERT_GT(ke, 1e-3);
  EXPECT_NEAR(work, ke, 1e-3 * ke);
}

TEST(Actuation, SpeedLoopReachesItsSetPoint) {
  OdeRover rover(exoter(), soil(), tm::EffectSet{}, terrain::Plane{}, weightless(), in_the_air());
  const int drive = rover.chassis().joint_index("drive_front_left");
  rover.set_joint_velocity(drive, 2.0);
  double max_torque = 0.0;
  for (int k = 0; k < 2000; ++k) {
    ASSERT_EQ(rover.step(), RoverStatus::ok);
    max_torque = std::max(max_torque, std::abs(rover.state().joints[static_cast<std::size_t>(drive)].torque_Nm));
  }
  EXPECT_NEAR(rover.joint_rate_rad_s(drive), 2.0, 1e-3);
  EXPECT_LE(max_torque, rover.chassis().joints[static_cast<std::size_t>(drive)].max_torque_Nm + 1e-9);
  EXPECT_GT(max_torque, 0.0);
}

TEST(Actuation, VoltageLimitCapsTheSpeed) {
  ChassisSpec chassis = exoter();
  const int drive = chassis.joint_index("drive_front_left");
  const MotorSpec& m = chassis.joints[static_cast<std::size_t>(drive)].motor;
  const double no_load_rad_s = m.voltage_limit_V / (m.torque_constant_Nm_A * m.gear_ratio);
  OdeRover rover(chassis, soil(), tm::EffectSet{}, terrain::Plane{}, weightless(), in_the_air());
  rover.set_joint_velocity(drive, 3.0 * no_load_rad_s);
  bool power_ok = true;
  for (int k = 0; k < 3000; ++k) {
    ASSERT_EQ(rover.step(), RoverStatus::ok);
    const JointState j = rover.state().joints[static_cast<std::size_t>(drive)];
    if (j.torque_Nm * j.rate_rad_s > 0.0 && j.electrical_power_W < j.torque_Nm * j.rate_rad_s) {
      power_ok = false;
    }
  }
  const double rate = rover.joint_rate_rad_s(drive);
  std::cout << "[actuation] no-load speed " << no_load_rad_s << " rad/s, reached " << rate << "\n";
  // The back-EMF bound is taken at the rate at the start of each step (explicit): the speed may
  // pass the no-load speed by the last step's increment, not more than 2 %.
  EXPECT_LE(rate, no_load_rad_s * 1.02);
  EXPECT_GT(rate, 0.9 * no_load_rad_s);
  EXPECT_LT(rover.state().joints[static_cast<std::size_t>(drive)].torque_limit_Nm,
            0.05 * rover.chassis().joints[static_cast<std::size_t>(drive)].max_torque_Nm);
  EXPECT_TRUE(power_ok);
}

TEST(Actuation, PositionLoopTracksAWalkingTarget) {
  OdeRover rover(exoter(), soil(), tm::EffectSet{}, terrain::Plane{}, weightless(), in_the_air());
  const int walk = rover.chassis().joint_index("walk_rear_right");
  const double target = 20.0 * std::numbers::pi / 180.0;
  rover.set_joint_position(walk, target);
  for (int k = 0; k < 2000; ++k) ASSERT_EQ(rover.step(), RoverStatus::ok);
  EXPECT_NEAR(rover.joint_angle_rad(walk), target, 1e-3);
  EXPECT_EQ(rover.state().joints[static_cast<std::size_t>(walk)].control, JointControl::position);
}

TEST(Actuation, BrakedWheelHoldsPositionOnASlope) {
  // On a 15 deg slope of firm soil the braked rover keeps every drive angle within 0.02 rad
  // after settling (integral action: PI on rate = PD on angle, no steady creep of the motor).
  tm::SoilParameters firm = soil();
  firm.k_phi *= 10.0;
  terrain::Plane slope{15.0 * std::numbers::pi / 180.0, 0.0};
  OdeRover rover(exoter(), firm, tm::EffectSet{}, slope);
  for (int k = 0; k < 1000; ++k) ASSERT_EQ(rover.step(), RoverStatus::ok);
  const RoverState a = rover.state();
  for (int k = 0; k < 2000; ++k) ASSERT_EQ(rover.step(), RoverStatus::ok);
  const RoverState b = rover.state();
  for (std::size_t j = 0; j < a.joints.size(); ++j) {
    if (rover.chassis().joints[j].role != JointRole::drive) continue;
    EXPECT_NEAR(b.joints[j].angle_rad, a.joints[j].angle_rad, 0.02) << a.joints[j].name;
  }
}

}  // namespace
}  // namespace roverlab::rover
