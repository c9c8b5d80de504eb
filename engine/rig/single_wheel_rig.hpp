// The dynamic single-wheel testbed of the RCAST paper §3 on ODE 0.16.
//
// The MIT wheel–terrain characterisation testbed (paper §3.2, Fig. 8; the CMU testbed works
// the same way): a wheel on a carriage that translates horizontally at a set speed and is free
// vertically, so the suspended mass rests on the wheel with the vertical load; the wheel is
// driven at a commanded angular speed, which with the carriage speed sets the slip ratio
// (paper Eq. 5); the last two seconds of a trial are averaged (paper §3.3).
//
// Unlike solve_quasi_static, sinkage here is a state of the multibody system: every step the
// rig reads the wheel state from ODE, evaluates the wheel–soil law at that state (no root
// finding; docs/model.md §5), applies the soil wrench to the wheel body and steps the world with
// dWorldStep. It is the quasi-static model's dynamic cross-check and the smallest exercise of
// the contact plumbing (frames, signs, force application) that the rover uses.
//
// Model (one ODE world per call, created and destroyed inside; gravity -g z, g = 9.80665):
//  - carriage: kinematic body moving along world +X at carriage_speed_m_s;
//  - mount: dynamic body on a vertical slider (world z) to the carriage, mass W/g - wheel_mass;
//  - wheel: dynamic body on a hinge to the mount about its axle (wheel-frame y), mass
//    wheel_mass, driven by the hinge motor at the commanded angular speed.
//  The suspended mass is M = W/g, so its weight is the vertical load W = M g. The wheel is
//  yawed by -beta about z, so the carriage velocity seen in the wheel frame (x heading, y axle,
//  z up) has the commanded slip angle beta = atan2(v_y, v_x) (docs/model.md §1). The soil surface
//  is the plane z = 0 (for a rut, the current surface; its history is in SoilMemory).
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/terramechanics/effects.hpp"
#include "engine/terramechanics/quadrature.hpp"
#include "engine/terramechanics/soil.hpp"
#include "engine/terramechanics/wheel.hpp"
#include "engine/terramechanics/wheel_soil.hpp"

namespace roverlab::rig {

/// Settings of one dynamic testbed run. Defaults reproduce the testbed procedure; the admissible
/// range of each field, with its reason, is in engine/rig/constants.hpp.
struct DynamicRigSettings {
  /// Fixed step of dWorldStep [s], > 0. dWorldStep (the exact Dantzig LCP), not QuickStep:
  /// QuickStep shuffles constraints with a process-wide random seed and is not reproducible
  /// when worlds step in parallel (docs/architecture.md "Data flow"). 1 ms resolves the vertical
  /// wheel–soil mode, whose natural frequency is about sqrt((n + 1/2) g / z) ~ 10–60 rad/s for
  /// sinkages of 5 mm to 5 cm (omega dt <= 0.06, far inside the explicit-force stability limit).
  double time_step_s = 0.001;
  /// Time driven at the commanded slip before the averaging window [s], >= 0. The vertical
  /// mode is critically damped (damping_ratio) with a time constant 1/omega_n <= 0.1 s, so 3 s
  /// is 30+ time constants: the start transient has decayed far below the averaging noise.
  double settle_time_s = 3.0;
  /// Length of the averaging window at the end of the run [s], >= time_step_s. Paper §3.3: the
  /// last two seconds of each trial are averaged.
  double average_time_s = 2.0;
  /// Horizontal carriage speed along world +X [m/s], > 0. The CMU testbed runs at 10 mm/s.
  double carriage_speed_m_s = 0.01;
  /// Wheel body mass [kg], > 0 and below W/g. Part of the suspended mass M = W/g; the rest,
  /// W/g - wheel_mass, is the mount on the vertical slider. 0.5 kg is a rover-wheel order of
  /// magnitude; at steady state (constant omega, no vertical motion) it has no effect.
  double wheel_mass_kg = 0.5;
  /// Vertical carriage damper c = 2 zeta sqrt(k M) as a fraction zeta of critical [-], >= 0,
  /// with k = dF_z/dz the local soil stiffness at the quasi-static sinkage and M = W/g.
  /// The baseline soil law is elastic in z (no hysteresis within a run), so without a damper
  /// the suspended mass would bounce on the soil spring for ever; the real testbed's slider
  /// friction plays this role. Critical damping (1) settles fastest without overshooting the
  /// equilibrium sinkage (an overshoot would be a plastic event on real soil). The damper
  /// force -c dz/dt vanishes at steady state, so it does not bias the averages.
  double damping_ratio = 1.0;

  /// Every problem with the settings, one message per bad field (name, expected range and
  /// unit, value found); empty if valid. Durations are rounded to whole steps, at most
  /// kMaxSteps of them in all.
  [[nodiscard]] std::vector<std::string> validate() const;
};

enum class RigStatus {
  ok,
  /// A body position, velocity or orientation, or the soil wrench, became NaN or infinite.
  nonfinite_state,
  /// The wheel sank to or below its axle (z >= r), outside the wheel–soil model's domain.
  sinkage_beyond_axle,
  /// The soil cannot carry the load with this wheel (quasi-static F_z < W up to z = r), or the
  /// quasi-static solution has no positive stiffness to damp around.
  no_equilibrium,
  /// dWorldStep reported a failure (ODE could not allocate its step memory).
  ode_error,
  /// The caller's stop predicate returned true (a wall-clock limit of the case).
  stopped,
};

[[nodiscard]] std::string_view to_string(RigStatus status);

/// Asked every kStopCheckSteps steps (engine/rig/constants.hpp) whether to stop the run (the
/// study's wall-clock limit; the rig itself never reads a clock). Empty: never stop.
using StopPredicate = std::function<bool()>;

/// The averaged outcome of one run (paper §3.3 steady-state means).
struct DynamicRigResult {
  RigStatus status = RigStatus::ok;
  /// Empty when ok; otherwise what failed, naming the simulated time and the body.
  std::string message;
  /// The soil wrench on the wheel, every field averaged over the window (DP, T, F_z, F_y, the
  /// breakdown and the angles); wheel frame, docs/model.md §1 signs. Zero unless status is ok.
  terramechanics::WheelSoilForces mean{};
  /// Mean sinkage z = r - axle height [m] over the window (0 unless ok).
  double mean_sinkage_m = 0.0;
  /// Mean measured slip ratio [-] (slip_ratio of the wheel's v_x and omega r; 0 unless ok).
  double mean_slip = 0.0;
  /// Mean measured slip angle atan2(v_y, v_x) [rad] (0 unless ok).
  double mean_slip_angle_rad = 0.0;
  /// What the testbed's sensors would read, from ODE's joint reactions, averaged over the
  /// window (0 unless ok). At steady state they equal mean.resisting_torque_Nm,
  /// mean.drawbar_pull_N and mean.lateral_force_N; they differ if the soil wrench is applied
  /// with a wrong sign or frame, which is why the cross-check test compares them.
  /// Hinge-motor torque on the wheel about the axle [N m] (the torque sensor).
  double mean_motor_torque_Nm = 0.0;
  /// Horizontal force of the wheel assembly on the carriage through the slider, along the
  /// heading [N] and along the axle [N] (the carriage force/torque transducer).
  double mean_carriage_drawbar_pull_N = 0.0;
  double mean_carriage_lateral_force_N = 0.0;
  /// Population standard deviation of the drawbar pull over the window [N] (0 unless ok).
  double drawbar_pull_std_N = 0.0;
  /// Simulated time reached [s]: settle + average when ok, the failure time otherwise.
  double simulated_time_s = 0.0;
  /// dWorldStep calls made.
  int steps = 0;
};

/// Runs the dynamic single-wheel testbed at one commanded slip and slip angle.
///
/// Creates its own ODE world (calling ensure_ode_initialised and ensure_ode_thread_data
/// first), so it may run on any thread, concurrently with other calls; the result depends
/// only on the arguments (bit-identical across runs and threads).
///
/// Procedure: solve the quasi-static sinkage at the commanded state (no_equilibrium if none)
/// for the damper; start with the wheel just touching the surface (z = 0) and every body
/// already moving at the commanded carriage and wheel speeds; every step, evaluate the
/// wheel–soil law at the measured state, apply it and dWorldStep; average the last
/// average_time_s. A physical failure (non-finite state, z >= r) ends the run with a status.
///
/// @param wheel          rim radius r > 0 [m] and width b > 0 [m] (grousers as the effects use)
/// @param soil           soil in SI (validated by the study readers)
/// @param effects        the wheel–soil model configuration
/// @param commanded_slip slip ratio s in [-1, 1) [-]; the rim speed is rim_speed_for_slip
///                       of the carriage speed along the heading. s = 1 (a wheel spinning
///                       on a moving carriage needs infinite speed) is rejected.
/// @param slip_angle_rad slip angle beta [rad], |beta| < pi/2
/// @param vertical_load_N load W [N] carried by the wheel, > wheel_mass g
/// @param memory         the rut under the wheel (multipass), virgin soil by default
/// @param rule           quadrature of the wheel–soil law
/// @param stop           asked every kStopCheckSteps steps; true ends the run with status
///                       stopped and the simulated time reached (empty: never)
/// @throws std::invalid_argument for bad arguments or settings (every problem listed).
[[nodiscard]] DynamicRigResult run_single_wheel_rig(
    const terramechanics::WheelGeometry& wheel, const terramechanics::SoilParameters& soil,
    const terramechanics::EffectSet& effects, double commanded_slip, double slip_angle_rad,
    double vertical_load_N, const terramechanics::SoilMemory& memory,
    const terramechanics::GaussLegendreRule& rule, const DynamicRigSettings& settings,
    const StopPredicate& stop = {});

}  // namespace roverlab::rig
