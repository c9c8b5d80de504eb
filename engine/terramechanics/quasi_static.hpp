// Quasi-static single wheel: the sinkage at which the soil carries the vertical load,
// F_z(z) = W (docs/model.md §3), by a bracketing root finder (Brent 1973, "Algorithms for
// Minimization without Derivatives", ch. 4) with the tolerances of constants.hpp.
#pragma once

#include "engine/terramechanics/wheel_soil.hpp"

namespace roverlab::terramechanics {

enum class QuasiStaticStatus {
  ok,
  /// F_z stays below W up to z = r: the soil cannot carry the load with this wheel.
  no_equilibrium,
  /// The bracket did not close within the iteration cap (not seen on monotone curves).
  not_converged,
};

struct QuasiStaticResult {
  QuasiStaticStatus status = QuasiStaticStatus::ok;
  /// Equilibrium sinkage below the current surface [m].
  double sinkage_m = 0.0;
  /// Forces at the equilibrium sinkage.
  WheelSoilForces forces{};
  /// Force evaluations used.
  int evaluations = 0;
};

/// Solves F_z(z) = vertical_load_N for z in (0, r) at the given slip and slip angle.
[[nodiscard]] QuasiStaticResult solve_quasi_static(const WheelGeometry& wheel,
                                                   const SoilParameters& soil,
                                                   const EffectSet& effects, double slip,
                                                   double slip_angle_rad, double vertical_load_N,
                                                   const SoilMemory& memory,
                                                   const GaussLegendreRule& rule);

}  // namespace roverlab::terramechanics
