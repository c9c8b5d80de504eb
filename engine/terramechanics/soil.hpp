// Soil parameters of the wheel–soil model, in SI.
//
// Pressure–sinkage: Bekker (RCAST paper Eq. 1). Shear strength: Mohr–Coulomb (Eq. 2) with the
// AS2TM adhesion limit (Eq. 3, minimum of the two). Shear–displacement: Janosi–Hanamoto (Eq. 4).
// Stress-peak coefficients a0, a1 and rebound ratio: Wong & Reece (1967), as in docs/model.md §3.
// Conversions from literature units (N/cm^(n+1), kPa, degrees, cm) live in units.hpp only.
#pragma once

#include <limits>

namespace roverlab::terramechanics {

/// One soil, every field SI. Defaults are the documented model defaults (docs/model.md §2–3);
/// fields without a physical default are NaN so that a forgotten value cannot pass unnoticed.
struct SoilParameters {
  static constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();

  /// Bekker sinkage exponent n [-], > 0.
  double n = kUnset;
  /// Bekker cohesive modulus k_c [N/m^(n+1)]; may be negative (plate fits on dry sand), but
  /// k_c/b + k_phi must be > 0 for the wheel width b in use.
  double k_c = kUnset;
  /// Bekker frictional modulus k_phi [N/m^(n+2)].
  double k_phi = kUnset;
  /// Mohr–Coulomb cohesion c [Pa], >= 0.
  double cohesion_Pa = 0.0;
  /// Internal friction angle phi [rad], in (0, pi/2). Input key: friction_angle_deg.
  double friction_angle_rad = kUnset;
  /// Janosi–Hanamoto longitudinal shear modulus K_x [m], > 0.
  double shear_modulus_m = kUnset;
  /// Janosi–Hanamoto lateral shear modulus K_y [m], > 0 (input default: equal to K_x).
  double lateral_shear_modulus_m = kUnset;
  /// Bulk density rho [kg/m^3], > 0 (bulldozing and grouser passive pressure use it).
  double density_kg_m3 = kUnset;
  /// Wong–Reece stress-peak coefficients: theta_m = (a0 + a1 s) theta_f [-].
  double a0 = 0.4;
  double a1 = 0.15;
  /// Rebound ratio lambda [-] in [0, 1): exit angle theta_r = -acos(1 - lambda z / r).
  double rebound_ratio = 0.0;
  /// AS2TM adhesion limit mu = min(slippery, grip) [-], > 0; infinity = no limit.
  double adhesion_limit = std::numeric_limits<double>::infinity();

  // --- AS2TM extras of the paper's Table 4 (carried with the soil; used by the effects) ---
  /// AS2TM shear offset [m] (sandy soils). Carried for provenance; see README §effects.
  double shear_offset_m = 0.0;
  /// AS2TM rolling-resistance correction [-]: resistance = coefficient * vertical load.
  /// NaN = not given (the rolling_resistance effect then needs its own coefficient).
  double rolling_resistance_coefficient = kUnset;
  /// AS2TM compaction capability [-] (Table 4). Carried for provenance only: its AS2TM
  /// definition is not published; the multipass effect uses its own documented parameters.
  double compaction_capability = kUnset;
  /// AS2TM soil stiffness c_B [N/m^3] and damping b [N s/m] (dynamic_contact, rover).
  double stiffness_N_m3 = kUnset;
  double damping_Ns_m = kUnset;
};

}  // namespace roverlab::terramechanics
