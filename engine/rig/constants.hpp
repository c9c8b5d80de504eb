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

}  // namespace roverlab::rig
