// Tuned constants of the dynamic single-wheel rig (engine/rig), each with unit and reason.
#pragma once

namespace roverlab::rig {

/// Hinge-motor torque limit dParamFMax as a multiple of W r [-] (W the vertical load, r the rim
/// radius). The testbed motor is speed-controlled; the rig models it as an ideal velocity
/// constraint, and ODE only needs a finite bound on the constraint torque. Soil torques stay
/// near or below W r (T / (W r) is about 0.2–0.6 on sands, and can reach ~1 with grousers), so
/// 1000 W r never binds yet keeps the LCP row bounded and well scaled.
inline constexpr double kMotorTorqueLimitPerLoadRadius = 1.0e3;

/// Step of the central difference dF_z/dz at the quasi-static sinkage, as a fraction of that
/// sinkage [-]. F_z(z) is smooth (~z^(n+1/2)) there; 1e-4 keeps the truncation error ~1e-8
/// relative and the round-off (F_z to ~1e-15 relative) ~1e-11 relative.
inline constexpr double kStiffnessStepFraction = 1.0e-4;

/// World error-reduction parameter ERP [-] (ODE's default, set explicitly so that results do
/// not depend on the library's build defaults): joint drift is corrected by 20 % per step.
inline constexpr double kErrorReductionParameter = 0.2;

/// World constraint force mixing CFM (ODE's double-precision default, set explicitly) in ODE's
/// units (m/N for a linear row, rad/(N m) for an angular one) per step. With T ~ 1 N m it softens
/// the motor row by ~1e-10 rad/s, nine orders below the commanded wheel speed.
inline constexpr double kConstraintForceMixing = 1.0e-10;

/// Steps between two calls of the caller's stop predicate [-]: a step costs ~3 us, so a
/// wall-clock predicate (~20 ns) costs < 0.02 % and a limit is met within ~0.2 ms.
inline constexpr long kStopCheckSteps = 64;
// Admissible ranges of DynamicRigSettings (checked by validate() and by the study reader, so
// that `roverlab check` rejects what the rig would). Each bounds a physical testbed, not a
// numerical convenience; the limits are generous by a factor of ten or more.

/// Step of dWorldStep [s]: 1 us to 10 ms. Below 1 us a 5 s trial needs 5e6 steps for nothing;
/// above 10 ms the explicit soil force is unstable on stiff soils (omega_n dt > 0.6).
inline constexpr double kMinTimeStep_s = 1.0e-6;
inline constexpr double kMaxTimeStep_s = 1.0e-2;

/// Longest settle and averaging phase [s] each: 600 s. Testbed trials last seconds (RCAST
/// paper §3.3: 2 s averaged); ten minutes of one commanded slip is beyond any testbed's travel.
inline constexpr double kMaxPhaseDuration_s = 600.0;

/// Most dWorldStep calls of one run [-]: 1e7 (about 30 s of computing at ~3 us per step), so
/// that a fine step and long phases together cannot make a case that never ends.
inline constexpr double kMaxSteps = 1.0e7;

/// Carriage speed [m/s]: 0.1 mm/s to 10 m/s. Testbeds run at 1–100 mm/s (CMU: 10 mm/s) and
/// rovers below 1 m/s.
inline constexpr double kMinCarriageSpeed_m_s = 1.0e-4;
inline constexpr double kMaxCarriageSpeed_m_s = 10.0;

/// Wheel body mass [kg]: 1 g to 1 t (planetary rover wheels weigh 0.1–30 kg); it must also stay
/// below W/g, the suspended mass it is part of (checked with the load).
inline constexpr double kMinWheelMass_kg = 1.0e-3;
inline constexpr double kMaxWheelMass_kg = 1.0e3;

/// Vertical damper as a fraction of critical [-]: 0 to 10. The explicit damper force is stable
/// for 2 zeta omega_n dt < 2; with omega_n <= 60 rad/s at the default 1 ms step that is
/// zeta < 16. Ten times critical is far overdamped already (the settling time grows as
/// 2 zeta / omega_n); at 1e200 the damper force overflows inside dWorldStep.
inline constexpr double kMaxDampingRatio = 10.0;

}  // namespace roverlab::rig
