// Actuators of the rover: the PI speed loop and the position loop of an actuated hinge, the
// torque bound of its DC motor, and the motor's current, voltage, power and energy accounts;
// pure functions of MotorSpec (chassis.hpp) and the joint's rates (no ODE).
//
// Every actuated hinge has one of two set-points: a SPEED (drive wheels, brakes at 0) or a
// POSITION (steering, walking; rate set-point = feed-forward + K_pos (target - angle), limited
// to max_rate_rad_s). The speed loop is a PI controller
//   tau = Kp (w_ref - w) + Ki integral (w_ref - w) dt
// realised IMPLICITLY on ODE's hinge motor row: with the row's constraint-force mixing
// CFM = 1/Kp the row solves tau = (v_set - w_next)/CFM = Kp (v_set - w_next) at the END of the
// step (ODE manual §3.8 "Soft constraint and constraint force mixing"; Smith, ODE 0.16
// joint.cpp dxJointLimitMotor::addLimot: the motor row's cfm is the joint's dParamCFM), with
// v_set = w_ref + (Ki/Kp) integral, so the proportional term is backward-Euler and stable at
// any gain; the integral is explicit with conditional anti-windup (frozen while saturated).
// The torque is bounded by the joint rating and the DC motor's current and voltage limits at
// the present speed: |tau| <= eta N k_t min(I_max, (V_max - k_t N |w|)/R) when motoring.
// After the step the applied torque is clamp(Kp (v_set - w_next)); the motor current, voltage
// and electrical power follow from MotorSpec (DC motor behind a gearbox: Hughes, "Electric
// Motors and Drives", 4th ed., ch. 3); the electrical energy drawn from the bus (no
// regeneration: negative power counts 0) and the shaft work are integrated per joint.
//
// A reduced wheel's spin (topology.hpp) couples to its motor by backward Euler on
//   I_s (Omega' - Omega) / dt = tau + T_0 + D (Omega' - Omega)
// (T_0 the explicit spin torque of the soil, D <= 0 its slope in Omega, tau the motor torque),
// so Omega' = Omega + (tau + T_0) / M with the impedance M = (I_s - D dt) / dt. The PI law of
// the motor row, tau = Kp (v_set - w_rel') with w_rel' = Omega' - w_c' . a, then reads
//   tau = K_eff (u + w_c' . a),  K_eff = 1 / (1/Kp + 1/M),  u = v_set - Omega - T_0 / M,
// linear in the carrier's end-of-step rate w_c' . a: the carrier's reaction -tau is exactly an
// ODE motor row on the carrier with velocity -u and CFM 1/K_eff (row force
// lambda = (c - J v') / CFM, ODE manual §3.8), bounded by the torque bound; ODE solves it with
// the rest of the rover, so the coupling is as implicit as the hinge motor's. A passive drive
// hinge with friction is the same row with Kp -> infinity (1/Kp = 0) and v_set = 0.
#pragma once

#include "engine/rover/chassis.hpp"

namespace roverlab::rover {

/// Largest joint torque [N m] the drive train can apply at joint rate w [rad/s] in the
/// direction `sign` (+1 or -1): the joint rating, the current limit, and, when motoring (torque
/// along the motion), the voltage limit less the back-EMF: |tau| <= eta N k_t (V - k_t N |w|)/R.
[[nodiscard]] double torque_bound_Nm(const JointSpec& joint, double rate_rad_s, double sign);

/// Rate set-point of the position loop [rad/s]: feed-forward + K_pos (target - angle), limited
/// to +-max_rate_rad_s.
[[nodiscard]] double position_loop_rate_rad_s(const MotorSpec& motor, double feedforward_rad_s,
                                              double target_rad, double angle_rad);

/// Velocity of the motor row [rad/s]: v_set = w_ref + (Ki/Kp) integral.
[[nodiscard]] double motor_row_velocity_rad_s(const MotorSpec& motor, double rate_ref_rad_s,
                                              double integral_rad);

/// Motor current [A], terminal voltage [V] and electrical power [W] (< 0: generating) for the
/// joint torque tau [N m] at the mean joint rate w [rad/s]: motor torque tau / (eta N) when
/// motoring (tau w >= 0), tau eta / N when back-driven; I = tau_m / k_t, V = R I + k_t N w.
struct MotorReading {
  double current_A = 0.0;
  double voltage_V = 0.0;
  double power_W = 0.0;
};
[[nodiscard]] MotorReading motor_reading(const MotorSpec& motor, double torque_Nm,
                                         double mean_rate_rad_s);

/// The running account of one actuated joint.
struct ActuatorAccount {
  /// Integral of the rate error [rad] (the PI loop's state).
  double integral_rad = 0.0;
  /// Applied torque in the last step [N m] and the motor's reading then.
  double torque_Nm = 0.0;
  MotorReading reading{};
  /// Since t = 0: electrical energy drawn (positive power only) [J], shaft work [J].
  double energy_J = 0.0;
  double work_J = 0.0;
};

/// One step's account after the step: the motor row's unbounded torque [N m] clamped to
/// +-bound, the integral advanced unless saturated (anti-windup), and power and work at the mean
/// rate of the step (the impulse tau dt acts while the rate goes from rate_before to rate_after,
/// its work is tau dt (rate_before + rate_after)/2, the kinetic-energy change it causes).
[[nodiscard]] ActuatorAccount account_step(const ActuatorAccount& before, const MotorSpec& motor,
                                           double unbounded_torque_Nm, double torque_bound_Nm,
                                           double rate_ref_rad_s, double rate_before_rad_s,
                                           double rate_after_rad_s, double dt_s);

/// Motor-row coefficients of a reduced wheel's spin (see the banner).
struct SpinMotorRow {
  /// K_eff = 1 / (1/Kp + 1/M) [N m s/rad] and u = v_set - Omega - T_0 / M [rad/s].
  double gain_Nms = 0.0;
  double offset_rad_s = 0.0;
};
/// The impedance M = (I_s - D dt) / dt [N m s/rad] of spin inertia I_s [kg m^2] and soil slope
/// D <= 0 [N m s/rad].
[[nodiscard]] double spin_impedance_Nms(double spin_inertia_kg_m2, double soil_slope_Nms,
                                        double dt_s);
/// The row for 1/Kp [rad/(N m s)] (0 for a friction hinge), v_set [rad/s], the spin rate Omega
/// [rad/s] and the explicit spin torque T_0 [N m].
[[nodiscard]] SpinMotorRow spin_motor_row(double impedance_Nms, double inverse_gain,
                                          double row_velocity_rad_s, double spin_rate_rad_s,
                                          double soil_torque_Nm);

}  // namespace roverlab::rover
