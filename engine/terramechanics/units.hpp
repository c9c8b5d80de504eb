// Unit conversions at the input boundary: literature units -> SI.
//
// docs/model.md §1: the engine is SI everywhere (m, kg, s, N, Pa, rad; Bekker k_c in N/m^(n+1),
// k_phi in N/m^(n+2)). Literature soil tables use cm, N/cm^(n+1), kN/m^(n+1), kPa, N/cm^2,
// g/cm^3 and degrees. This header is the ONE place where such values become SI; every built-in
// soil (builtin_soils.cpp) and every input reader converts through these functions, never
// through hand-converted numbers.
//
// Bekker moduli (RCAST paper Eq. 1, p = (k_c/b + k_phi) z^n): because the unit of k_c is
// force / length^(n+1) and that of k_phi is force / length^(n+2), changing the length unit from
// cm to m multiplies them by 100^(n+1) and 100^(n+2): e.g. 0.65 N/cm^(n+1) with n = 1.1 is
// 0.65 * 100^2.1 = 10 301.8 N/m^2.1. When the length unit is already the metre (Wong's
// kN/m^(n+1), kN/m^(n+2)) only the force unit changes and the exponent drops out.
#pragma once

#include <numbers>

#include "engine/terramechanics/constants.hpp"

namespace roverlab::terramechanics {

// --- Conversion factors (exact by definition of the units) ---------------------------------
/// Centimetres in one metre [cm/m].
inline constexpr double kCentimetresPerMetre_cm_per_m = 100.0;
/// Millimetres in one metre [mm/m].
inline constexpr double kMillimetresPerMetre_mm_per_m = 1000.0;
/// Pascals in one kilopascal [Pa/kPa].
inline constexpr double kPascalsPerKilopascal_Pa_per_kPa = 1000.0;
/// Newtons in one kilonewton [N/kN].
inline constexpr double kNewtonsPerKilonewton_N_per_kN = 1000.0;
/// Square centimetres in one square metre [cm^2/m^2] (1 N/cm^2 = 1e4 Pa).
inline constexpr double kSquareCentimetresPerSquareMetre_cm2_per_m2 = 1.0e4;
/// Cubic centimetres in one cubic metre [cm^3/m^3] (1 N/cm^3 = 1e6 N/m^3).
inline constexpr double kCubicCentimetresPerCubicMetre_cm3_per_m3 = 1.0e6;
/// kg/m^3 in one g/cm^3 [(kg/m^3)/(g/cm^3)].
inline constexpr double kKgPerM3PerGPerCm3 = 1000.0;
/// Degrees in half a turn [deg] (pi rad).
inline constexpr double kDegreesPerHalfTurn_deg = 180.0;
/// Degrees per radian [deg/rad] and radians per degree [rad/deg]: the one angle conversion of
/// every module (inputs in *_deg keys, SI radians inside).
inline constexpr double kDegPerRad = 180.0 / std::numbers::pi;
inline constexpr double kRadPerDeg = std::numbers::pi / 180.0;
// Standard gravity (to turn a density into Reece's unit weight gamma = rho g) is the module's
// kStandardGravity_m_s2 of constants.hpp.

// --- Bekker pressure-sinkage moduli ---------------------------------------------------------
/// Bekker cohesive modulus k_c: N/cm^(n+1) -> N/m^(n+1), i.e. value * 100^(n+1).
/// `n` is the sinkage exponent of the same soil [-]. NaN in, NaN out (no validation here:
/// SoilParameters validation rejects bad soils).
double bekker_kc_from_N_per_cm(double value_N_per_cm_pow_n_plus_1, double n);
/// Bekker frictional modulus k_phi: N/cm^(n+2) -> N/m^(n+2), i.e. value * 100^(n+2).
double bekker_kphi_from_N_per_cm(double value_N_per_cm_pow_n_plus_2, double n);
/// Inverse of bekker_kc_from_N_per_cm: N/m^(n+1) -> N/cm^(n+1) (for listings and tests).
double bekker_kc_to_N_per_cm(double value_N_per_m_pow_n_plus_1, double n);
/// Inverse of bekker_kphi_from_N_per_cm: N/m^(n+2) -> N/cm^(n+2).
double bekker_kphi_to_N_per_cm(double value_N_per_m_pow_n_plus_2, double n);

/// Wong's k_c in kN/m^(n+1) -> N/m^(n+1) (x 1000; the length unit is already the metre, so
/// the exponent n does not enter).
constexpr double kc_from_kN_per_m(double value_kN_per_m_pow_n_plus_1) {
  return value_kN_per_m_pow_n_plus_1 * kNewtonsPerKilonewton_N_per_kN;
}
/// Wong's k_phi in kN/m^(n+2) -> N/m^(n+2) (x 1000).
constexpr double kphi_from_kN_per_m(double value_kN_per_m_pow_n_plus_2) {
  return value_kN_per_m_pow_n_plus_2 * kNewtonsPerKilonewton_N_per_kN;
}

/// Reece's dimensionless frictional modulus k'_phi -> the Bekker k_phi [N/m^(n+2)] that gives
/// the same pressure for a plate (wheel) of width `reference_width_m`.
///
/// Reece (1965): p = (c k'_c + gamma b k'_phi) (z/b)^n, so its frictional part equals Bekker's
/// k_phi z^n with k_phi = gamma k'_phi b^(1-n). For n != 1 the equivalence holds only at
/// b = reference_width_m; at another width the Bekker form is off by (b/b_ref)^(1-n).
/// `unit_weight_N_m3` = rho g [N/m^3], `reference_width_m` > 0 [m].
double bekker_kphi_from_reece(double k_phi_reece, double n, double unit_weight_N_m3,
                              double reference_width_m);

// --- Stresses, lengths, angles, densities ---------------------------------------------------
/// kPa -> Pa.
constexpr double pascal_from_kPa(double value_kPa) {
  return value_kPa * kPascalsPerKilopascal_Pa_per_kPa;
}
/// N/cm^2 -> Pa.
constexpr double pascal_from_N_per_cm2(double value_N_per_cm2) {
  return value_N_per_cm2 * kSquareCentimetresPerSquareMetre_cm2_per_m2;
}
/// cm -> m.
constexpr double metre_from_cm(double value_cm) {
  return value_cm / kCentimetresPerMetre_cm_per_m;
}
/// mm -> m.
constexpr double metre_from_mm(double value_mm) {
  return value_mm / kMillimetresPerMetre_mm_per_m;
}
/// deg -> rad.
constexpr double radian_from_degree(double value_deg) {
  return value_deg * (std::numbers::pi / kDegreesPerHalfTurn_deg);
}
/// rad -> deg.
constexpr double degree_from_radian(double value_rad) {
  return value_rad * (kDegreesPerHalfTurn_deg / std::numbers::pi);
}
/// g/cm^3 -> kg/m^3.
constexpr double kg_per_m3_from_g_per_cm3(double value_g_per_cm3) {
  return value_g_per_cm3 * kKgPerM3PerGPerCm3;
}
/// N/cm^3 -> N/m^3 (e.g. the AS2TM soil stiffness c_B of the paper's Table 4).
constexpr double N_per_m3_from_N_per_cm3(double value_N_per_cm3) {
  return value_N_per_cm3 * kCubicCentimetresPerCubicMetre_cm3_per_m3;
}

}  // namespace roverlab::terramechanics
