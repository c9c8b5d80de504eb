// Tests of the actuator laws and motor accounts (engine/rover/actuator.hpp) against hand
// numbers: the torque bound from the current, voltage and rating limits, the position loop, the
// motor row's velocity, current/voltage/power when motoring and when back-driven, the energy
// account (no regeneration, anti-windup), and the reduced spin's motor row against the
// backward-Euler equations it stands for.
#include <gtest/gtest.h>

#include "engine/rover/actuator.hpp"

namespace roverlab::rover {
namespace {

// Hand numbers of a few operations on O(1) values: round-off of a few ulps.
constexpr double kTolerance = 1.0e-12;

// k_t = 0.03 N m/A, R = 1 ohm, 24 V, 5 A, N = 100, eta = 0.7 (MotorSpec defaults), rated
// 100 N m: eta N k_t = 2.1 N m per ampere at the joint.
JointSpec drive_joint() {
  JointSpec j;
  j.type = JointType::actuated_revolute;
  j.role = JointRole::drive;
  j.max_torque_Nm = 100.0;
  return j;
}

TEST(TorqueBound, CurrentLimitAtRest) {
  EXPECT_NEAR(torque_bound_Nm(drive_joint(), 0.0, 1.0), 2.1 * 5.0, kTolerance);
}

TEST(TorqueBound, BackEmfLimitsTheMotoringCurrent) {
  const JointSpec j = drive_joint();
  // 5 rad/s: back-EMF 0.03 x 500 = 15 V, (24 - 15) / 1 = 9 A > 5 A: still the current limit.
  EXPECT_NEAR(torque_bound_Nm(j, 5.0, 1.0), 10.5, kTolerance);
  // 7 rad/s: 21 V, 3 A -> 6.3 N m; motoring backwards alike.
  EXPECT_NEAR(torque_bound_Nm(j, 7.0, 1.0), 6.3, 1.0e-11);
  EXPECT_NEAR(torque_bound_Nm(j, -7.0, -1.0), 6.3, 1.0e-11);
  // Beyond the no-load speed 24 V / (k_t N) = 8 rad/s no motoring torque is left.
  EXPECT_EQ(torque_bound_Nm(j, 10.0, 1.0), 0.0);
  // Braking against the motion is not limited by the back-EMF.
  EXPECT_NEAR(torque_bound_Nm(j, 7.0, -1.0), 10.5, kTolerance);
}

TEST(TorqueBound, TheRatingCaps) {
  JointSpec j = drive_joint();
  j.max_torque_Nm = 5.0;
  EXPECT_EQ(torque_bound_Nm(j, 0.0, 1.0), 5.0);
}

TEST(PositionLoop, ProportionalWithFeedForwardAndRateLimit) {
  const MotorSpec m{};  // K_pos = 10 /s, 2 rad/s
  EXPECT_NEAR(position_loop_rate_rad_s(m, 0.1, 0.2, 0.15), 0.6, kTolerance);
  EXPECT_EQ(position_loop_rate_rad_s(m, 0.0, 1.0, 0.0), 2.0);
  EXPECT_EQ(position_loop_rate_rad_s(m, 0.0, -1.0, 0.0), -2.0);
}

TEST(MotorRowVelocity, AddsTheIntegralOverKp) {
  const MotorSpec m{};  // Ki / Kp = 500 / 50 = 10 /s
  EXPECT_NEAR(motor_row_velocity_rad_s(m, 1.5, 0.004), 1.54, kTolerance);
}

TEST(MotorReading, MotoringAndBackDriven) {
  const MotorSpec m{};
  // 2.1 N m at 1 rad/s, motoring: tau_m = 2.1 / 70 = 0.03 N m, I = 1 A, V = 1 + 3 = 4 V, 4 W.
  const MotorReading motoring = motor_reading(m, 2.1, 1.0);
  EXPECT_NEAR(motoring.current_A, 1.0, kTolerance);
  EXPECT_NEAR(motoring.voltage_V, 4.0, kTolerance);
  EXPECT_NEAR(motoring.power_W, 4.0, kTolerance);
  // -2.1 N m at 1 rad/s, back-driven: tau_m = -2.1 x 0.7 / 100 = -0.0147 N m, I = -0.49 A,
  // V = -0.49 + 3 = 2.51 V, P = -1.2299 W (generating).
  const MotorReading braking = motor_reading(m, -2.1, 1.0);
  EXPECT_NEAR(braking.current_A, -0.49, kTolerance);
  EXPECT_NEAR(braking.voltage_V, 2.51, kTolerance);
  EXPECT_NEAR(braking.power_W, -0.49 * 2.51, kTolerance);
}

TEST(AccountStep, IntegratesEnergyAndWorkAtTheMeanRate) {
  const MotorSpec m{};
  // Rate 0.9 -> 1.1 rad/s (mean 1), torque 2.1 N m for 10 ms: 4 W -> 0.04 J, work 0.021 J;
  // the integral gains (1.5 - 1.1) x 0.01 = 0.004 rad.
  const ActuatorAccount a = account_step(ActuatorAccount{}, m, 2.1, 10.5, 1.5, 0.9, 1.1, 0.01);
  EXPECT_NEAR(a.torque_Nm, 2.1, kTolerance);
  EXPECT_NEAR(a.integral_rad, 0.004, kTolerance);
  EXPECT_NEAR(a.reading.power_W, 4.0, kTolerance);
  EXPECT_NEAR(a.energy_J, 0.04, kTolerance);
  EXPECT_NEAR(a.work_J, 0.021, kTolerance);
  // A second step adds to the totals.
  const ActuatorAccount b = account_step(a, m, 2.1, 10.5, 1.5, 0.9, 1.1, 0.01);
  EXPECT_NEAR(b.energy_J, 0.08, kTolerance);
  EXPECT_NEAR(b.integral_rad, 0.008, kTolerance);
}

TEST(AccountStep, NoRegenerationAndAntiWindup) {
  const MotorSpec m{};
  // Back-driven: negative power draws nothing, the shaft work is negative.
  const ActuatorAccount generating = account_step(ActuatorAccount{}, m, -2.1, 10.5, 1.0, 1.0, 1.0, 0.01);
  EXPECT_LT(generating.reading.power_W, 0.0);
  EXPECT_EQ(generating.energy_J, 0.0);
  EXPECT_NEAR(generating.work_J, -0.021, kTolerance);
  // Saturated: the torque is the bound, the integral frozen.
  ActuatorAccount before;
  before.integral_rad = 0.3;
  const ActuatorAccount saturated = account_step(before, m, 20.0, 10.5, 2.0, 0.0, 0.0, 0.01);
  EXPECT_EQ(saturated.torque_Nm, 10.5);
  EXPECT_EQ(saturated.integral_rad, 0.3);
}

TEST(SpinMotorRow, SolvesTheBackwardEulerSpinWithThePiLaw) {
  // I_s = 0.1 kg m^2, D = -5 N m s/rad, dt = 2 ms: M = (0.1 + 0.01) / 0.002 = 55 N m s/rad.
  const double impedance = spin_impedance_Nms(0.1, -5.0, 0.002);
  EXPECT_NEAR(impedance, 55.0, 1.0e-11);
  const double kp = 50.0;
  const double v_set = 1.2;
  const double omega = 1.0;
  const double soil_torque = -3.0;
  const SpinMotorRow row = spin_motor_row(impedance, 1.0 / kp, v_set, omega, soil_torque);
  EXPECT_NEAR(row.gain_Nms, 1.0 / (1.0 / kp + 1.0 / 55.0), 1.0e-11);
  // Cross-check at a carrier rate w_c: tau = K_eff (u + w_c) must satisfy both
  // Omega' = Omega + (tau + T_0) / M and tau = Kp (v_set - (Omega' - w_c)).
  const double w_c = 0.05;
  const double tau = row.gain_Nms * (row.offset_rad_s + w_c);
  const double omega_next = omega + (tau + soil_torque) / impedance;
  EXPECT_NEAR(tau, kp * (v_set - (omega_next - w_c)), 1.0e-10);
  // Limit: a friction hinge (1/Kp = 0) has K_eff = M.
  EXPECT_NEAR(spin_motor_row(impedance, 0.0, 0.0, omega, soil_torque).gain_Nms, impedance, 1.0e-11);
}

}  // namespace
}  // namespace roverlab::rover
