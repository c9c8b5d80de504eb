// Actuator control laws and motor accounts (see actuator.hpp for the equations and sources).
#include "engine/rover/actuator.hpp"

#include <algorithm>
#include <cmath>

namespace roverlab::rover {

double torque_bound_Nm(const JointSpec& joint, double rate_rad_s, double sign) {
  const MotorSpec& m = joint.motor;
  const double motor_speed = m.gear_ratio * rate_rad_s;
  const double to_joint = m.gear_efficiency * m.gear_ratio * m.torque_constant_Nm_A;
  double current = m.current_limit_A;
  if (sign * motor_speed > 0.0) {
    current = std::min(current, std::max(0.0, (m.voltage_limit_V - m.torque_constant_Nm_A *
                                                                        std::abs(motor_speed)) /
                                                  m.resistance_ohm));
  }
  return std::min(joint.max_torque_Nm, to_joint * current);
}

double position_loop_rate_rad_s(const MotorSpec& motor, double feedforward_rad_s,
                                double target_rad, double angle_rad) {
  return std::clamp(feedforward_rad_s + motor.position_gain_1_s * (target_rad - angle_rad),
                    -motor.max_rate_rad_s, motor.max_rate_rad_s);
}

double motor_row_velocity_rad_s(const MotorSpec& motor, double rate_ref_rad_s,
                                double integral_rad) {
  return rate_ref_rad_s +
         motor.speed_integral_gain_Nm_rad / motor.speed_gain_Nms_rad * integral_rad;
}

MotorReading motor_reading(const MotorSpec& motor, double torque_Nm, double mean_rate_rad_s) {
  const bool motoring = torque_Nm * mean_rate_rad_s >= 0.0;
  const double motor_torque = motoring ? torque_Nm / (motor.gear_efficiency * motor.gear_ratio)
                                       : torque_Nm * motor.gear_efficiency / motor.gear_ratio;
  MotorReading out;
  out.current_A = motor_torque / motor.torque_constant_Nm_A;
  out.voltage_V = motor.resistance_ohm * out.current_A +
                  motor.torque_constant_Nm_A * motor.gear_ratio * mean_rate_rad_s;
  out.power_W = out.voltage_V * out.current_A;
  return out;
}

ActuatorAccount account_step(const ActuatorAccount& before, const MotorSpec& motor,
                             double unbounded_torque_Nm, double torque_bound_Nm,
                             double rate_ref_rad_s, double rate_before_rad_s,
                             double rate_after_rad_s, double dt_s) {
  ActuatorAccount out = before;
  out.torque_Nm = std::clamp(unbounded_torque_Nm, -torque_bound_Nm, torque_bound_Nm);
  if (std::abs(unbounded_torque_Nm) < torque_bound_Nm) {
    out.integral_rad += (rate_ref_rad_s - rate_after_rad_s) * dt_s;
  }
  const double w_mean = 0.5 * (rate_before_rad_s + rate_after_rad_s);
  out.reading = motor_reading(motor, out.torque_Nm, w_mean);
  out.energy_J += std::max(out.reading.power_W, 0.0) * dt_s;
  out.work_J += out.torque_Nm * w_mean * dt_s;
  return out;
}

double spin_impedance_Nms(double spin_inertia_kg_m2, double soil_slope_Nms, double dt_s) {
  return (spin_inertia_kg_m2 - soil_slope_Nms * dt_s) / dt_s;
}

SpinMotorRow spin_motor_row(double impedance_Nms, double inverse_gain, double row_velocity_rad_s,
                            double spin_rate_rad_s, double soil_torque_Nm) {
  SpinMotorRow out;
  out.gain_Nms = 1.0 / (inverse_gain + 1.0 / impedance_Nms);
  out.offset_rad_s = row_velocity_rad_s - spin_rate_rad_s - soil_torque_Nm / impedance_Nms;
  return out;
}

}  // namespace roverlab::rover
