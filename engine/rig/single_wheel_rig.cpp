// The dynamic single-wheel testbed (see single_wheel_rig.hpp; RCAST paper §3.2–3.3).
// Blocks:
//  [R1] argument and settings checks (all problems in one std::invalid_argument);
//  [R2] quasi-static sinkage (docs/model.md §3) and the local soil stiffness dF_z/dz there, which
//       sizes the vertical damper c = 2 zeta sqrt(k M);
//  [R3] the ODE world: kinematic carriage, mount on a vertical slider, wheel on a motored hinge;
//  [R4] the step loop: measured state -> evaluate_wheel_soil (docs/model.md §5, no root finding)
//       -> soil wrench and damper force -> dWorldStep; averages over the final window.
#include "engine/rig/single_wheel_rig.hpp"

#include <ode/ode.h>

#include <charconv>
#include <climits>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "engine/rig/constants.hpp"
#include "engine/rig/ode_runtime.hpp"
#include "engine/terramechanics/constants.hpp"
#include "engine/terramechanics/quasi_static.hpp"

namespace roverlab::rig {
namespace tm = roverlab::terramechanics;

namespace {

// Gravity [m/s^2]: the vertical load is W = M g with the suspended mass M = W / g.
constexpr double kGravity_m_s2 = tm::kStandardGravity_m_s2;
constexpr double kHalfPi = 0.5 * std::numbers::pi;

struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;
};
Vec3 vec_of(const dReal* v) { return {v[0], v[1], v[2]}; }
double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
bool all_finite(const dReal* v, int count) {
  for (int i = 0; i < count; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

// Shortest round-trip decimal text of a value (for messages).
std::string text(double value) {
  char buffer[32];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof buffer, value);
  return error == std::errc{} ? std::string(buffer, end) : std::string("?");
}
std::string text(long value) { return std::to_string(value); }

// Step counts of the settle and averaging phases (durations rounded to whole steps).
struct StepPlan {
  long settle_steps = 0;
  long average_steps = 0;
};
StepPlan plan_of(const DynamicRigSettings& settings) {
  return {std::lround(settings.settle_time_s / settings.time_step_s),
          std::lround(settings.average_time_s / settings.time_step_s)};
}

// [R1] Every problem with the arguments, then one exception listing them all.
void check_arguments(const tm::WheelGeometry& wheel, double commanded_slip,
                     double slip_angle_rad, double vertical_load_N,
                     const DynamicRigSettings& settings) {
  std::vector<std::string> errors = settings.validate();
  if (!(wheel.radius_m > 0.0) || !std::isfinite(wheel.radius_m)) {
    errors.push_back("wheel.radius_m: expected a finite radius > 0 m, found " +
                     text(wheel.radius_m));
  }
  if (!(wheel.width_m > 0.0) || !std::isfinite(wheel.width_m)) {
    errors.push_back("wheel.width_m: expected a finite width > 0 m, found " + text(wheel.width_m));
  }
  if (commanded_slip == 1.0) {
    errors.push_back(
        "commanded_slip: 1 is not allowed (a wheel spinning in place on a moving carriage "
        "needs an infinite rim speed); expected a slip ratio in [-1, 1)");
  } else if (!(commanded_slip >= -1.0 && commanded_slip < 1.0)) {
    errors.push_back("commanded_slip: expected a slip ratio in [-1, 1), found " +
                     text(commanded_slip));
  }
  if (!(std::abs(slip_angle_rad) < kHalfPi)) {
    errors.push_back("slip_angle_rad: expected |beta| < pi/2 rad, found " + text(slip_angle_rad));
  }
  const double wheel_weight_N = settings.wheel_mass_kg * kGravity_m_s2;
  if (!(vertical_load_N > wheel_weight_N) || !std::isfinite(vertical_load_N)) {
    errors.push_back("vertical_load_N: expected a finite load above the wheel's own weight " +
                     text(wheel_weight_N) + " N (wheel_mass_kg g; the rest hangs on the slider), found " +
                     text(vertical_load_N));
  }
  if (errors.empty()) return;
  std::string message = "run_single_wheel_rig: invalid input:";
  for (const std::string& error : errors) message += "\n  " + error;
  throw std::invalid_argument(message);
}

// Running sums of the averaged quantities, in a fixed order (deterministic).
class WindowAverage {
 public:
  void add(const tm::WheelSoilForces& f, double sinkage_m, double slip, double slip_angle_rad) {
    ++count_;
    sum_.normal_force_N += f.normal_force_N;
    sum_.drawbar_pull_N += f.drawbar_pull_N;
    sum_.resisting_torque_Nm += f.resisting_torque_Nm;
    sum_.lateral_force_N += f.lateral_force_N;
    sum_.thrust_N += f.thrust_N;
    sum_.compaction_resistance_N += f.compaction_resistance_N;
    sum_.bulldozing_resistance_N += f.bulldozing_resistance_N;
    sum_.rolling_resistance_N += f.rolling_resistance_N;
    sum_.side_wall_force_N += f.side_wall_force_N;
    sum_.entry_angle_rad += f.entry_angle_rad;
    sum_.exit_angle_rad += f.exit_angle_rad;
    sum_.max_stress_angle_rad += f.max_stress_angle_rad;
    sum_.max_normal_stress_Pa += f.max_normal_stress_Pa;
    sinkage_sum_m_ += sinkage_m;
    slip_sum_ += slip;
    slip_angle_sum_rad_ += slip_angle_rad;
    // Welford's update for the drawbar-pull variance (no cancellation on a near-constant signal).
    const double delta_N = f.drawbar_pull_N - dp_mean_N_;
    dp_mean_N_ += delta_N / static_cast<double>(count_);
    dp_m2_N2_ += delta_N * (f.drawbar_pull_N - dp_mean_N_);
  }

  // The joint reactions of the step that sample started (see DynamicRigResult).
  void add_sensors(double motor_torque_Nm, double carriage_drawbar_pull_N,
                   double carriage_lateral_force_N) {
    motor_torque_sum_Nm_ += motor_torque_Nm;
    carriage_drawbar_pull_sum_N_ += carriage_drawbar_pull_N;
    carriage_lateral_force_sum_N_ += carriage_lateral_force_N;
  }

  void write_to(DynamicRigResult& result) const {
    if (count_ == 0) return;
    const double inv = 1.0 / static_cast<double>(count_);
    tm::WheelSoilForces& m = result.mean;
    m.normal_force_N = sum_.normal_force_N * inv;
    m.drawbar_pull_N = sum_.drawbar_pull_N * inv;
    m.resisting_torque_Nm = sum_.resisting_torque_Nm * inv;
    m.lateral_force_N = sum_.lateral_force_N * inv;
    m.thrust_N = sum_.thrust_N * inv;
    m.compaction_resistance_N = sum_.compaction_resistance_N * inv;
    m.bulldozing_resistance_N = sum_.bulldozing_resistance_N * inv;
    m.rolling_resistance_N = sum_.rolling_resistance_N * inv;
    m.side_wall_force_N = sum_.side_wall_force_N * inv;
    m.entry_angle_rad = sum_.entry_angle_rad * inv;
    m.exit_angle_rad = sum_.exit_angle_rad * inv;
    m.max_stress_angle_rad = sum_.max_stress_angle_rad * inv;
    m.max_normal_stress_Pa = sum_.max_normal_stress_Pa * inv;
    m.status = tm::ContactStatus::ok;  // a sample beyond the axle ends the run
    result.mean_sinkage_m = sinkage_sum_m_ * inv;
    result.mean_slip = slip_sum_ * inv;
    result.mean_slip_angle_rad = slip_angle_sum_rad_ * inv;
    result.mean_motor_torque_Nm = motor_torque_sum_Nm_ * inv;
    result.mean_carriage_drawbar_pull_N = carriage_drawbar_pull_sum_N_ * inv;
    result.mean_carriage_lateral_force_N = carriage_lateral_force_sum_N_ * inv;
    result.drawbar_pull_std_N = std::sqrt(dp_m2_N2_ * inv);  // population standard deviation
  }

 private:
  long count_ = 0;
  tm::WheelSoilForces sum_{};
  double sinkage_sum_m_ = 0.0;
  double slip_sum_ = 0.0;
  double slip_angle_sum_rad_ = 0.0;
  double motor_torque_sum_Nm_ = 0.0;
  double carriage_drawbar_pull_sum_N_ = 0.0;
  double carriage_lateral_force_sum_N_ = 0.0;
  double dp_mean_N_ = 0.0;
  double dp_m2_N2_ = 0.0;
};

// Ends a run with a recorded failure (never an exception for a physical failure).
DynamicRigResult failure(RigStatus status, std::string message, long step, double time_step_s) {
  DynamicRigResult result{};
  result.status = status;
  result.message = std::move(message);
  result.steps = static_cast<int>(step);
  result.simulated_time_s = static_cast<double>(step) * time_step_s;
  return result;
}

// " of body 'NAME' at t = T s (step K)": the where and when of a failure message.
std::string where(const char* body, long step, double time_step_s) {
  return std::string(" of body '") + body + "' at t = " +
         text(static_cast<double>(step) * time_step_s) + " s (step " + text(step) + ")";
}

// The first body among {mount, wheel} whose state is not finite, or nullptr.
const char* first_nonfinite_body(dBodyID mount, dBodyID wheel) {
  const std::pair<const char*, dBodyID> bodies[] = {{"mount", mount}, {"wheel", wheel}};
  for (const auto& [name, body] : bodies) {
    if (!all_finite(dBodyGetPosition(body), 3) || !all_finite(dBodyGetLinearVel(body), 3) ||
        !all_finite(dBodyGetAngularVel(body), 3) || !all_finite(dBodyGetQuaternion(body), 4)) {
      return name;
    }
  }
  return nullptr;
}

}  // namespace

std::string_view to_string(RigStatus status) {
  switch (status) {
    case RigStatus::ok: return "ok";
    case RigStatus::nonfinite_state: return "nonfinite_state";
    case RigStatus::sinkage_beyond_axle: return "sinkage_beyond_axle";
    case RigStatus::no_equilibrium: return "no_equilibrium";
    case RigStatus::ode_error: return "ode_error";
    case RigStatus::stopped: return "stopped";
  }
  return "unknown";
}

std::vector<std::string> DynamicRigSettings::validate() const {
  std::vector<std::string> errors;
  auto in_range = [](double value, double lo, double hi) { return value >= lo && value <= hi; };
  if (!in_range(time_step_s, kMinTimeStep_s, kMaxTimeStep_s)) {
    errors.push_back("time_step_s: expected a step in [" + text(kMinTimeStep_s) + ", " +
                     text(kMaxTimeStep_s) + "] s, found " + text(time_step_s));
    return errors;  // the step counts below need a valid step
  }
  if (!in_range(settle_time_s, 0.0, kMaxPhaseDuration_s)) {
    errors.push_back("settle_time_s: expected a duration in [0, " + text(kMaxPhaseDuration_s) +
                     "] s, found " + text(settle_time_s));
  }
  if (!in_range(average_time_s, time_step_s, kMaxPhaseDuration_s)) {
    errors.push_back("average_time_s: expected a duration in [time_step_s (" + text(time_step_s) +
                     " s), " + text(kMaxPhaseDuration_s) + "] s, found " + text(average_time_s));
  }
  // Step counts in double first: lround of a count beyond long's range is unspecified.
  const double step_count = settle_time_s / time_step_s + average_time_s / time_step_s;
  if (errors.empty() && !(step_count <= kMaxSteps)) {
    errors.push_back("settle_time_s + average_time_s: expected at most " + text(kMaxSteps) +
                     " steps of time_step_s (" + text(time_step_s) + " s), found " +
                     text(step_count));
  }
  if (!in_range(carriage_speed_m_s, kMinCarriageSpeed_m_s, kMaxCarriageSpeed_m_s)) {
    errors.push_back("carriage_speed_m_s: expected a speed in [" + text(kMinCarriageSpeed_m_s) +
                     ", " + text(kMaxCarriageSpeed_m_s) + "] m/s, found " +
                     text(carriage_speed_m_s));
  }
  if (!in_range(wheel_mass_kg, kMinWheelMass_kg, kMaxWheelMass_kg)) {
    errors.push_back("wheel_mass_kg: expected a mass in [" + text(kMinWheelMass_kg) + ", " +
                     text(kMaxWheelMass_kg) + "] kg, found " + text(wheel_mass_kg));
  }
  if (!in_range(damping_ratio, 0.0, kMaxDampingRatio)) {
    errors.push_back("damping_ratio: expected a fraction of critical in [0, " +
                     text(kMaxDampingRatio) + "], found " + text(damping_ratio));
  }
  return errors;
}

DynamicRigResult run_single_wheel_rig(const tm::WheelGeometry& wheel,
                                      const tm::SoilParameters& soil,
                                      const tm::EffectSet& effects, double commanded_slip,
                                      double slip_angle_rad, double vertical_load_N,
                                      const tm::SoilMemory& memory,
                                      const tm::GaussLegendreRule& rule,
                                      const DynamicRigSettings& settings,
                                      const StopPredicate& stop) {
  check_arguments(wheel, commanded_slip, slip_angle_rad, vertical_load_N, settings);
  ensure_ode_initialised();
  ensure_ode_thread_data();

  const double r = wheel.radius_m;
  const double dt = settings.time_step_s;
  const double suspended_mass_kg = vertical_load_N / kGravity_m_s2;  // W = M g
  const StepPlan plan = plan_of(settings);
  const long total_steps = plan.settle_steps + plan.average_steps;

  // [R2] Quasi-static equilibrium at the commanded state, and the soil stiffness there.
  const tm::QuasiStaticResult qs = tm::solve_quasi_static(
      wheel, soil, effects, commanded_slip, slip_angle_rad, vertical_load_N, memory, rule);
  if (qs.status != tm::QuasiStaticStatus::ok) {
    const std::string why =
        qs.status == tm::QuasiStaticStatus::no_equilibrium
            ? "the soil cannot carry W = " + text(vertical_load_N) +
                  " N: quasi-static F_z stays below W up to z = r = " + text(r) + " m"
            : "the quasi-static sinkage did not converge (last z = " + text(qs.sinkage_m) + " m)";
    return failure(RigStatus::no_equilibrium, "no equilibrium" + where("wheel", 0, dt) + ": " + why,
                   0, dt);
  }
  tm::ContactState probe{};
  probe.slip = commanded_slip;
  probe.slip_angle_rad = slip_angle_rad;
  const double stiffness_step_m = kStiffnessStepFraction * qs.sinkage_m;
  probe.sinkage_m = qs.sinkage_m + stiffness_step_m;
  const double fz_above_N =
      tm::evaluate_wheel_soil(wheel, soil, effects, probe, memory, rule).normal_force_N;
  probe.sinkage_m = qs.sinkage_m - stiffness_step_m;
  const double fz_below_N =
      tm::evaluate_wheel_soil(wheel, soil, effects, probe, memory, rule).normal_force_N;
  const double soil_stiffness_N_m = (fz_above_N - fz_below_N) / (2.0 * stiffness_step_m);
  if (!(soil_stiffness_N_m > 0.0) || !std::isfinite(soil_stiffness_N_m)) {
    return failure(RigStatus::no_equilibrium,
                   "no stable equilibrium" + where("wheel", 0, dt) +
                       ": soil stiffness dF_z/dz = " + text(soil_stiffness_N_m) +
                       " N/m at the quasi-static sinkage " + text(qs.sinkage_m) + " m",
                   0, dt);
  }
  const double damper_Ns_m =
      2.0 * settings.damping_ratio * std::sqrt(soil_stiffness_N_m * suspended_mass_kg);

  // Commanded kinematics: heading yawed by -beta so that the carriage velocity (+X) has slip
  // angle beta in the wheel frame; rim speed from the carriage speed along the heading.
  const double yaw_rad = -slip_angle_rad;
  const double v_m_s = settings.carriage_speed_m_s;
  const Vec3 axle_in_world{-std::sin(yaw_rad), std::cos(yaw_rad), 0.0};
  const double wheel_speed_rad_s =
      tm::rim_speed_for_slip(v_m_s * std::cos(slip_angle_rad), commanded_slip) / r;

  // [R3] The world. Start: wheel just touching the surface (axle at height r, z = 0), every
  // body already at the commanded carriage and wheel speeds. The testbed's carriage and motor
  // are speed-controlled, so the slip is imposed from the first step; the only transient is
  // the vertical settling of the load onto the soil, which settle_time_s lets decay.
  // Joint reactions (ODE writes them every step); declared before the world that points at them.
  dJointFeedback slider_reaction{};
  dJointFeedback hinge_reaction{};
  OdeWorld world;
  dWorldID w = world.get();
  dWorldSetGravity(w, 0.0, 0.0, -kGravity_m_s2);
  dWorldSetERP(w, kErrorReductionParameter);
  dWorldSetCFM(w, kConstraintForceMixing);

  dMatrix3 yaw_rotation;
  dRFromAxisAndAngle(yaw_rotation, 0.0, 0.0, 1.0, yaw_rad);

  // Carriage: kinematic (infinite mass, velocity imposed), translating along world +X.
  dBodyID carriage = dBodyCreate(w);
  dBodySetPosition(carriage, 0.0, 0.0, r);
  dBodySetKinematic(carriage);
  dBodySetLinearVel(carriage, v_m_s, 0.0, 0.0);

  // Mount: the suspended mass other than the wheel, on the vertical slider. Its rotation is
  // locked by the slider, so its inertia (a solid sphere of radius r) only conditions the LCP.
  dBodyID mount = dBodyCreate(w);
  dBodySetPosition(mount, 0.0, 0.0, r);
  dBodySetRotation(mount, yaw_rotation);
  dMass mount_mass;
  dMassSetSphereTotal(&mount_mass, suspended_mass_kg - settings.wheel_mass_kg, r);
  dBodySetMass(mount, &mount_mass);
  dBodySetLinearVel(mount, v_m_s, 0.0, 0.0);

  // Wheel: a solid cylinder about its body y axis (the axle), spinning at the commanded speed.
  dBodyID wheel_body = dBodyCreate(w);
  dBodySetPosition(wheel_body, 0.0, 0.0, r);
  dBodySetRotation(wheel_body, yaw_rotation);
  dMass wheel_mass;
  dMassSetCylinderTotal(&wheel_mass, settings.wheel_mass_kg, 2, r, wheel.width_m);
  dBodySetMass(wheel_body, &wheel_mass);
  dBodySetLinearVel(wheel_body, v_m_s, 0.0, 0.0);
  dBodySetAngularVel(wheel_body, wheel_speed_rad_s * axle_in_world.x,
                     wheel_speed_rad_s * axle_in_world.y, 0.0);

  dJointID slider = dJointCreateSlider(w, nullptr);
  dJointAttach(slider, mount, carriage);
  dJointSetSliderAxis(slider, 0.0, 0.0, 1.0);
  dJointSetFeedback(slider, &slider_reaction);

  // Hinge motor: an ideal speed controller (velocity row of the LCP), bounded only because ODE
  // needs a finite bound (kMotorTorqueLimitPerLoadRadius W r never binds).
  dJointID hinge = dJointCreateHinge(w, nullptr);
  dJointAttach(hinge, wheel_body, mount);
  dJointSetHingeAnchor(hinge, 0.0, 0.0, r);
  dJointSetHingeAxis(hinge, axle_in_world.x, axle_in_world.y, axle_in_world.z);
  dJointSetHingeParam(hinge, dParamVel, wheel_speed_rad_s);
  dJointSetHingeParam(hinge, dParamFMax, kMotorTorqueLimitPerLoadRadius * vertical_load_N * r);
  dJointSetFeedback(hinge, &hinge_reaction);

  // [R4] Step loop. Sample k is the state at t_k = k dt, the soil wrench applied over
  // [t_k, t_k + dt] and the joint reactions of that step; samples k >= settle_steps form the
  // averaging window. The state after the last step is checked too.
  WindowAverage window;
  for (long step = 0;; ++step) {
    // Read and check the state.
    if (const char* body = first_nonfinite_body(mount, wheel_body)) {
      return failure(RigStatus::nonfinite_state, "non-finite state" + where(body, step, dt),
                     step, dt);
    }
    const Vec3 centre = vec_of(dBodyGetPosition(wheel_body));
    const double sinkage_m = r - centre.z;  // surface plane z = 0; z <= 0: no contact
    if (sinkage_m >= r) {
      return failure(RigStatus::sinkage_beyond_axle,
                     "sinkage " + text(sinkage_m) + " m >= wheel radius " + text(r) + " m" +
                         where("wheel", step, dt),
                     step, dt);
    }
    if (step == total_steps) break;
    if (stop && step % kStopCheckSteps == 0 && stop()) {
      return failure(RigStatus::stopped, "stopped by the caller" + where("wheel", step, dt), step,
                     dt);
    }

    // Wheel frame from the hinge: y along the axle, z up (the surface normal), x = y × z.
    dVector3 axle_raw;
    dJointGetHingeAxis(hinge, axle_raw);
    const Vec3 axle = vec_of(axle_raw);
    const double horizontal_axle_length = std::hypot(axle.x, axle.y);  // 1 up to joint drift
    const Vec3 heading{axle.y / horizontal_axle_length, -axle.x / horizontal_axle_length, 0.0};
    const Vec3 velocity = vec_of(dBodyGetLinearVel(wheel_body));
    const double v_x_m_s = dot(velocity, heading);
    const double v_y_m_s = dot(velocity, axle);
    const double omega_rad_s = dot(vec_of(dBodyGetAngularVel(wheel_body)), axle);

    // The wheel–soil law at the measured state (no root finding; docs/model.md §5).
    tm::ContactState state{};
    state.sinkage_m = sinkage_m;
    state.slip = tm::slip_ratio(v_x_m_s, omega_rad_s * r);
    state.slip_angle_rad = std::atan2(v_y_m_s, v_x_m_s);
    state.sinkage_rate_m_s = -velocity.z;
    const tm::WheelSoilForces forces =
        tm::evaluate_wheel_soil(wheel, soil, effects, state, memory, rule);
    if (!std::isfinite(forces.drawbar_pull_N) || !std::isfinite(forces.lateral_force_N) ||
        !std::isfinite(forces.normal_force_N) || !std::isfinite(forces.resisting_torque_Nm)) {
      return failure(RigStatus::nonfinite_state,
                     "non-finite soil wrench (DP " + text(forces.drawbar_pull_N) + " N, F_y " +
                         text(forces.lateral_force_N) + " N, F_z " + text(forces.normal_force_N) +
                         " N, T " + text(forces.resisting_torque_Nm) + " N m) on the state" +
                         where("wheel", step, dt),
                     step, dt);
    }
    if (step >= plan.settle_steps) {
      window.add(forces, sinkage_m, state.slip, state.slip_angle_rad);
    }

    // Soil wrench at the wheel centre (resultants about the axle, docs/model.md §1): DP along the
    // heading, F_y along the axle, F_z up; the resisting torque T acts as -T about the axle.
    const Vec3 force_in_world{
        forces.drawbar_pull_N * heading.x + forces.lateral_force_N * axle.x,
        forces.drawbar_pull_N * heading.y + forces.lateral_force_N * axle.y,
        forces.drawbar_pull_N * heading.z + forces.lateral_force_N * axle.z +
            forces.normal_force_N};
    dBodyAddForce(wheel_body, force_in_world.x, force_in_world.y, force_in_world.z);
    dBodyAddTorque(wheel_body, -forces.resisting_torque_Nm * axle.x,
                   -forces.resisting_torque_Nm * axle.y, -forces.resisting_torque_Nm * axle.z);

    // Vertical carriage damper on the mount, on the slider's relative vertical velocity.
    const double slider_rate_m_s =
        dBodyGetLinearVel(mount)[2] - dBodyGetLinearVel(carriage)[2];
    const double damper_force_N = -damper_Ns_m * slider_rate_m_s;
    if (!std::isfinite(damper_force_N)) {
      return failure(RigStatus::nonfinite_state,
                     "non-finite damper force (" + text(damper_force_N) + " N)" +
                         where("mount", step, dt),
                     step, dt);
    }
    dBodyAddForce(mount, 0.0, 0.0, damper_force_N);

    if (dWorldStep(w, dt) == 0) {
      return failure(RigStatus::ode_error,
                     "dWorldStep failed (ODE could not allocate its step memory)" +
                         where("wheel", step, dt),
                     step, dt);
    }
    // Sensor readings of this step: the motor torque on the wheel (body 1 of the hinge) about
    // the axle; the force of the assembly on the carriage is minus the slider's force on the
    // mount (body 1 of the slider), resolved in the wheel frame.
    if (step >= plan.settle_steps) {
      const Vec3 slider_force_on_mount_N = vec_of(slider_reaction.f1);
      window.add_sensors(dot(vec_of(hinge_reaction.t1), axle),
                         -dot(slider_force_on_mount_N, heading),
                         -dot(slider_force_on_mount_N, axle));
    }
  }

  DynamicRigResult result{};
  result.status = RigStatus::ok;
  result.steps = static_cast<int>(total_steps);
  result.simulated_time_s = static_cast<double>(total_steps) * dt;
  window.write_to(result);
  return result;
}

}  // namespace roverlab::rig
