// Built-in soil sets (see builtin_soils.hpp and SOILS.md).
//
// Every literature value below is a named constant in the unit of its source (unit in the
// name) and becomes SI only through units.hpp. Values the source does not give are marked
// "ASSUMED" in the constant's comment, in the soil's source string and in SOILS.md.
#include "engine/terramechanics/builtin_soils.hpp"

#include <algorithm>
#include <array>
#include <cstddef>

#include "engine/terramechanics/units.hpp"

namespace roverlab::terramechanics {

namespace {

// --- Model defaults (docs/model.md §2-3), set explicitly on every soil ------------------
/// Wong-Reece stress-peak coefficients, used by every source below that states them
/// (Ishigami 2007 uses the same values).
constexpr double kDefaultA0 = 0.4;
constexpr double kDefaultA1 = 0.15;
/// Cohesion of a dry, clean sand whose source gives none [kPa] (ASSUMED where used).
constexpr double kCohesionlessSand_kPa = 0.0;

/// The fields every soil shares: stress-peak defaults, K_y = K_x unless the source says
/// otherwise, no adhesion limit and no AS2TM extras (they stay at their soil.hpp defaults).
SoilParameters base_parameters(double n, double k_c_N_per_m_pow_n_plus_1,
                               double k_phi_N_per_m_pow_n_plus_2, double cohesion_Pa,
                               double friction_angle_rad, double shear_modulus_m,
                               double density_kg_m3) {
  SoilParameters soil;
  soil.n = n;
  soil.k_c = k_c_N_per_m_pow_n_plus_1;
  soil.k_phi = k_phi_N_per_m_pow_n_plus_2;
  soil.cohesion_Pa = cohesion_Pa;
  soil.friction_angle_rad = friction_angle_rad;
  soil.shear_modulus_m = shear_modulus_m;
  soil.lateral_shear_modulus_m = shear_modulus_m;
  soil.density_kg_m3 = density_kg_m3;
  soil.a0 = kDefaultA0;
  soil.a1 = kDefaultA1;
  return soil;
}

// ============================================================================================
// RCAST paper: R. Bauer, W. Leung, T. Barfoot, "Development of a dynamic simulation tool for the
// ExoMars rover", Proc. 8th i-SAIRAS, Munich, 2005. Units as printed in its Tables 2-4.
// ============================================================================================
namespace rcast {
// Table 2 (RCAST slope-climbing simulations): shared values of both soils.
constexpr double kTable2SinkageExponent = 1.0;
constexpr double kTable2Kc_N_per_cm_pow_n_plus_1 = 0.14;
constexpr double kTable2Kphi_N_per_cm_pow_n_plus_2 = 0.82;
/// Table 2 gives a single K; used for both K_x and K_y.
constexpr double kTable2ShearModulus_cm = 1.6;
constexpr double kCloddyDensity_g_per_cm3 = 1.55;
constexpr double kCloddyFrictionAngle_deg = 37.0;
constexpr double kCloddyCohesion_N_per_cm2 = 0.017;
constexpr double kMixedDriftDensity_g_per_cm3 = 1.35;
constexpr double kMixedDriftFrictionAngle_deg = 33.1;
constexpr double kMixedDriftCohesion_N_per_cm2 = 0.022;

// Table 3 (measured, MIT dry sand) and Table 4 (tuned, 18-grouser wheel): shared values.
constexpr double kMitDensity_g_per_cm3 = 1.605;
constexpr double kMitSinkageExponent = 1.1;
constexpr double kMitKc_N_per_cm_pow_n_plus_1 = 0.65;
constexpr double kMitShearModulus_cm = 1.5;
constexpr double kMitFrictionAngle_deg = 32.0;
/// Table 3 does not list cohesion; Table 4 states c = 0 ("assumed negligible for the dry sandy
/// soil"). ASSUMED 0 for Table 3 too.
constexpr double kMitCohesion_N_per_cm2 = 0.0;
constexpr double kTable3Kphi_N_per_cm_pow_n_plus_2 = 3.35;
constexpr double kTable4Kphi_N_per_cm_pow_n_plus_2 = 1.80;
// Table 4 AS2TM extras.
constexpr double kTable4Damping_Ns_per_m = 4000.0;
constexpr double kTable4Stiffness_N_per_cm3 = 1500.0;
constexpr double kTable4Slippery = 0.35;
constexpr double kTable4Grip = 1.1;
constexpr double kTable4ShearOffset_cm = 0.16;
constexpr double kTable4RollingResistanceCorrection = 0.05;
constexpr double kTable4CompactionCapability = 2.3;
}  // namespace rcast


BuiltinSoil cloddy() {
  using namespace rcast;
  SoilParameters soil = base_parameters(
      kTable2SinkageExponent,
      bekker_kc_from_N_per_cm(kTable2Kc_N_per_cm_pow_n_plus_1, kTable2SinkageExponent),
      bekker_kphi_from_N_per_cm(kTable2Kphi_N_per_cm_pow_n_plus_2, kTable2SinkageExponent),
      pascal_from_N_per_cm2(kCloddyCohesion_N_per_cm2),
      radian_from_degree(kCloddyFrictionAngle_deg), metre_from_cm(kTable2ShearModulus_cm),
      kg_per_m3_from_g_per_cm3(kCloddyDensity_g_per_cm3));
  return {"cloddy", "Cloddy soil used for RCAST ExoMars slope-climbing simulations",
          "RCAST paper Table 2, column 'Cloddy' (all of rho, n, k_c, k_phi, K, phi, c given). "
          "K = 1.6 cm is used for both K_x and K_y; a0, a1 = model defaults (not given). "
          "Source: R. Bauer, W. Leung, T. Barfoot, "
          "\"Development of a dynamic simulation tool for the ExoMars rover\", Proc. 8th "
          "i-SAIRAS, Munich, 2005 (the RCAST paper)",
          soil};
}

BuiltinSoil mixed_drift_cloddy() {
  using namespace rcast;
  SoilParameters soil = base_parameters(
      kTable2SinkageExponent,
      bekker_kc_from_N_per_cm(kTable2Kc_N_per_cm_pow_n_plus_1, kTable2SinkageExponent),
      bekker_kphi_from_N_per_cm(kTable2Kphi_N_per_cm_pow_n_plus_2, kTable2SinkageExponent),
      pascal_from_N_per_cm2(kMixedDriftCohesion_N_per_cm2),
      radian_from_degree(kMixedDriftFrictionAngle_deg), metre_from_cm(kTable2ShearModulus_cm),
      kg_per_m3_from_g_per_cm3(kMixedDriftDensity_g_per_cm3));
  return {"mixed_drift_cloddy",
          "Mixed drift-cloddy soil used for RCAST ExoMars slope-climbing simulations",
          "RCAST paper Table 2, column 'Mixed Drift-Cloddy' (all of rho, n, k_c, k_phi, K, phi, "
          "c given). K = 1.6 cm is used for both K_x and K_y; a0, a1 = model defaults (not "
          "given). Source: R. Bauer, W. Leung, T. Barfoot, "
          "\"Development of a dynamic simulation tool for the ExoMars rover\", Proc. 8th "
          "i-SAIRAS, Munich, 2005 (the RCAST paper)",
          soil};
}

BuiltinSoil mit_dry_sand_measured() {
  using namespace rcast;
  SoilParameters soil = base_parameters(
      kMitSinkageExponent,
      bekker_kc_from_N_per_cm(kMitKc_N_per_cm_pow_n_plus_1, kMitSinkageExponent),
      bekker_kphi_from_N_per_cm(kTable3Kphi_N_per_cm_pow_n_plus_2, kMitSinkageExponent),
      pascal_from_N_per_cm2(kMitCohesion_N_per_cm2), radian_from_degree(kMitFrictionAngle_deg),
      metre_from_cm(kMitShearModulus_cm), kg_per_m3_from_g_per_cm3(kMitDensity_g_per_cm3));
  return {"mit_dry_sand_measured",
          "Dry sand of the MIT FSRL wheel-terrain testbed, as measured (plates, direct shear, "
          "pile slope)",
          "RCAST paper Table 3 (measured: rho, n, k_c, k_phi, K, phi). Cohesion NOT GIVEN in "
          "Table 3: set to 0 (Table 4 calls it negligible for this dry sand). K used for K_x "
          "and K_y; a0, a1 = model defaults. Source: R. Bauer, W. Leung, T. Barfoot, "
          "\"Development of a dynamic simulation tool for the ExoMars rover\", Proc. 8th "
          "i-SAIRAS, Munich, 2005 (the RCAST paper)",
          soil};
}

BuiltinSoil mit_dry_sand_tuned() {
  using namespace rcast;
  SoilParameters soil = base_parameters(
      kMitSinkageExponent,
      bekker_kc_from_N_per_cm(kMitKc_N_per_cm_pow_n_plus_1, kMitSinkageExponent),
      bekker_kphi_from_N_per_cm(kTable4Kphi_N_per_cm_pow_n_plus_2, kMitSinkageExponent),
      pascal_from_N_per_cm2(kMitCohesion_N_per_cm2), radian_from_degree(kMitFrictionAngle_deg),
      metre_from_cm(kMitShearModulus_cm), kg_per_m3_from_g_per_cm3(kMitDensity_g_per_cm3));
  // AS2TM uses the smaller of 'slippery' and 'grip' (paper §4.1).
  soil.adhesion_limit = std::min(kTable4Slippery, kTable4Grip);
  soil.shear_offset_m = metre_from_cm(kTable4ShearOffset_cm);
  soil.rolling_resistance_coefficient = kTable4RollingResistanceCorrection;
  soil.compaction_capability = kTable4CompactionCapability;
  soil.stiffness_N_m3 = N_per_m3_from_N_per_cm3(kTable4Stiffness_N_per_cm3);
  soil.damping_Ns_m = kTable4Damping_Ns_per_m;
  return {"mit_dry_sand_tuned",
          "MIT FSRL dry sand, AS2TM parameters tuned on the 18-grouser wheel (sinkage, DP)",
          "RCAST paper Table 4 (tuned: rho, n, k_c, k_phi, K, c = 0, phi, b = 4000 N s/m, "
          "c_B = 1500 N/cm^3, slippery 0.35, grip 1.1 -> adhesion limit min = 0.35, shear "
          "offset 0.16 cm, rolling resistance correction 0.05, compaction capability 2.3). K "
          "used for K_x and K_y; a0, a1 = model defaults. Source: R. Bauer, W. Leung, T. Barfoot, "
          "\"Development of a dynamic simulation tool for the ExoMars rover\", Proc. 8th "
          "i-SAIRAS, Munich, 2005 (the RCAST paper)",
          soil};
}

// ============================================================================================
// CMU single-wheel testbed sand: data/cmu_smooth_wheel/cmu_sandbox_plate_bekker_fits.csv, row
// "bekker_all_plates_b=plate_radius, all 9 plate tests, large" (already SI in the file).
// ============================================================================================
namespace cmu {
constexpr double kSinkageExponent = 1.328;
constexpr double kKc_N_per_m_pow_n_plus_1 = -172281.0;
constexpr double kKphi_N_per_m_pow_n_plus_2 = 9373028.0;
/// data/cmu_smooth_wheel/SOURCE.md: bulk density 1.33 g/cm^3.
constexpr double kDensity_g_per_cm3 = 1.33;
/// data/cmu_smooth_wheel/SOURCE.md: angle of repose 29 deg; used as the STARTING friction angle
/// (uncalibrated).
constexpr double kAngleOfRepose_deg = 29.0;
/// ASSUMED: no shear test of this sand exists; starting K borrowed from the measured dry sand
/// of the RCAST paper's Table 3 (MIT testbed, direct shear), 1.5 cm. To be calibrated.
constexpr double kStartingShearModulus_cm = 1.5;
}  // namespace cmu

BuiltinSoil cmu_sand() {
  SoilParameters soil = base_parameters(
      cmu::kSinkageExponent, cmu::kKc_N_per_m_pow_n_plus_1, cmu::kKphi_N_per_m_pow_n_plus_2,
      pascal_from_kPa(kCohesionlessSand_kPa), radian_from_degree(cmu::kAngleOfRepose_deg),
      metre_from_cm(cmu::kStartingShearModulus_cm),
      kg_per_m3_from_g_per_cm3(cmu::kDensity_g_per_cm3));
  return {"cmu_sand",
          "CMU single-wheel testbed dry sand (K10-mini wheel tests); pressure-sinkage from the "
          "large-sandbox plate tests, SHEAR PARAMETERS UNCALIBRATED starting values",
          "n, k_c, k_phi: Bekker fit over all 9 large-sandbox plate tests with b = plate radius "
          "(data/cmu_smooth_wheel/cmu_sandbox_plate_bekker_fits.csv; raw data: GitHub "
          "robomechanics/3d-terramechanics, C. Pavlov & A. M. Johnson, Carnegie Mellon "
          "University; k_c < 0 is the fit's value). Density 1.33 g/cm^3 and angle of repose "
          "29 deg as stated with the data (data/cmu_smooth_wheel/SOURCE.md). "
          "UNCALIBRATED: phi = angle of repose as a starting value; c = 0 ASSUMED (dry sand); "
          "K = 1.5 cm ASSUMED (RCAST Table 3 dry sand, used for K_x and K_y). The calibrated "
          "shear set belongs in the CMU example study file (studies/examples), not here.",
          soil};
}

// ============================================================================================
// ESA ES-3 (Leighton Buzzard DA30 silica sand), ExoTeR tests. No published Bekker/shear set
// could be verified: ASSUMED analogue = the measured MIT dry sand (RCAST Table 3).
// ============================================================================================
BuiltinSoil es3_sand() {
  using namespace rcast;
  SoilParameters soil = base_parameters(
      kMitSinkageExponent,
      bekker_kc_from_N_per_cm(kMitKc_N_per_cm_pow_n_plus_1, kMitSinkageExponent),
      bekker_kphi_from_N_per_cm(kTable3Kphi_N_per_cm_pow_n_plus_2, kMitSinkageExponent),
      pascal_from_kPa(kCohesionlessSand_kPa), radian_from_degree(kMitFrictionAngle_deg),
      metre_from_cm(kMitShearModulus_cm), kg_per_m3_from_g_per_cm3(kMitDensity_g_per_cm3));
  return {"es3_sand",
          "ESA ES-3 coarse silica sand (Leighton Buzzard DA30), ExoMars/ExoTeR testbeds - "
          "ASSUMED ANALOGUE SET, not measured ES-3 values",
          "ASSUMED: every parameter is taken from the measured MIT dry sand of the RCAST paper "
          "Table 3 (n 1.1, k_c 0.65 N/cm^2.1, k_phi 3.35 N/cm^3.1, K 1.5 cm, phi 32 deg, "
          "rho 1.605 g/cm^3), with c = 0 (clean dry silica sand). Chosen as a dry sand measured "
          "with plates sized for a small rover wheel (ExoTeR: 14 cm x 9 cm). ES-3 identity "
          "(Leighton Buzzard DA30, grains 300-800 um, grain density 2.6 g/cm^3, i.e. porosity "
          "0.38 at this bulk density) from the UCF Planetary Simulant Database entry 'ES-X', "
          "citing C. Brunskill et al., \"Characterisation of martian soil simulants for the "
          "ExoMars rover testbed\", J. Terramechanics 48 (2011) 419-438, and T. P. Gouache et "
          "al., Planet. Space Sci. 59 (2011) 779-787. Brunskill et al. report Bekker and shear "
          "values for ES-3 but their numbers could not be read here: replace this set with "
          "them. The ExoTeR soil also had 20 % gravel, not represented.",
          soil};
}

// ============================================================================================
// Wong, Theory of Ground Vehicles: Bekker terrain values (kN/m^(n+1), kN/m^(n+2), kPa, deg).
// Wong's table gives no K and no density: both ASSUMED below.
// ============================================================================================
namespace wong {
// Dry sand (Land Locomotion Lab., LLL), 0 % moisture.
constexpr double kDrySandN = 1.1;
constexpr double kDrySandKc_kN_per_m_pow_n_plus_1 = 0.99;
constexpr double kDrySandKphi_kN_per_m_pow_n_plus_2 = 1528.43;
constexpr double kDrySandCohesion_kPa = 1.04;
constexpr double kDrySandFrictionAngle_deg = 28.0;
/// ASSUMED (not in Wong's table): loose-sand order of magnitude.
constexpr double kDrySandShearModulus_cm = 2.5;
/// ASSUMED (not in Wong's table): typical dry sand bulk density.
constexpr double kDrySandDensity_g_per_cm3 = 1.6;
// Sandy loam (LLL), 15 % moisture.
constexpr double kSandyLoamN = 0.7;
constexpr double kSandyLoamKc_kN_per_m_pow_n_plus_1 = 5.27;
constexpr double kSandyLoamKphi_kN_per_m_pow_n_plus_2 = 1515.04;
constexpr double kSandyLoamCohesion_kPa = 1.72;
constexpr double kSandyLoamFrictionAngle_deg = 29.0;
/// ASSUMED (not in Wong's table).
constexpr double kSandyLoamShearModulus_cm = 2.5;
/// ASSUMED (not in Wong's table): typical moist sandy loam bulk density.
constexpr double kSandyLoamDensity_g_per_cm3 = 1.7;
// Clayey soil (Thailand), 38 % moisture.
constexpr double kClayeySoilN = 0.5;
constexpr double kClayeySoilKc_kN_per_m_pow_n_plus_1 = 13.19;
constexpr double kClayeySoilKphi_kN_per_m_pow_n_plus_2 = 692.15;
constexpr double kClayeySoilCohesion_kPa = 4.14;
constexpr double kClayeySoilFrictionAngle_deg = 13.0;
/// ASSUMED (not in Wong's table): between clay at maximum compaction (~0.6 cm) and sand.
constexpr double kClayeySoilShearModulus_cm = 1.0;
/// ASSUMED (not in Wong's table): typical wet clayey soil bulk density.
constexpr double kClayeySoilDensity_g_per_cm3 = 1.8;
}  // namespace wong

BuiltinSoil wong_dry_sand() {
  using namespace wong;
  SoilParameters soil = base_parameters(
      kDrySandN, kc_from_kN_per_m(kDrySandKc_kN_per_m_pow_n_plus_1),
      kphi_from_kN_per_m(kDrySandKphi_kN_per_m_pow_n_plus_2),
      pascal_from_kPa(kDrySandCohesion_kPa), radian_from_degree(kDrySandFrictionAngle_deg),
      metre_from_cm(kDrySandShearModulus_cm), kg_per_m3_from_g_per_cm3(kDrySandDensity_g_per_cm3));
  return {"wong_dry_sand", "Dry sand (Land Locomotion Laboratory), 0 % moisture",
          "J. Y. Wong, Theory of Ground Vehicles, 4th ed., Wiley, 2008, ch. 2, table of Bekker "
          "terrain values (after Bekker), row 'Dry sand (LLL)': n 1.1, k_c 0.99 kN/m^(n+1), "
          "k_phi 1528.43 kN/m^(n+2), c 1.04 kPa, phi 28 deg. Book not read here: values "
          "cross-checked against an independent public reuse citing Wong 2008; table number "
          "not verified. K = 2.5 cm (K_x = K_y) and rho = 1.6 g/cm^3 ASSUMED (not in the table); "
          "a0, a1 = model defaults.",
          soil};
}

BuiltinSoil wong_sandy_loam() {
  using namespace wong;
  SoilParameters soil = base_parameters(
      kSandyLoamN, kc_from_kN_per_m(kSandyLoamKc_kN_per_m_pow_n_plus_1),
      kphi_from_kN_per_m(kSandyLoamKphi_kN_per_m_pow_n_plus_2),
      pascal_from_kPa(kSandyLoamCohesion_kPa), radian_from_degree(kSandyLoamFrictionAngle_deg),
      metre_from_cm(kSandyLoamShearModulus_cm),
      kg_per_m3_from_g_per_cm3(kSandyLoamDensity_g_per_cm3));
  return {"wong_sandy_loam", "Sandy loam (Land Locomotion Laboratory), 15 % moisture",
          "J. Y. Wong, Theory of Ground Vehicles, 4th ed., Wiley, 2008, ch. 2, table of Bekker "
          "terrain values, row 'Sandy loam (LLL), 15 % moisture': n 0.7, k_c 5.27 kN/m^(n+1), "
          "k_phi 1515.04 kN/m^(n+2), c 1.72 kPa, phi 29 deg. (This row is LLL sandy loam, not "
          "the Michigan sandy loam of Strong/Buchele.) Book not read here: values cross-checked "
          "against an independent public reuse citing Wong 2008. K = 2.5 cm (K_x = K_y) and "
          "rho = 1.7 g/cm^3 ASSUMED (not in the table); a0, a1 = model defaults.",
          soil};
}

BuiltinSoil wong_clayey_soil() {
  using namespace wong;
  SoilParameters soil = base_parameters(
      kClayeySoilN, kc_from_kN_per_m(kClayeySoilKc_kN_per_m_pow_n_plus_1),
      kphi_from_kN_per_m(kClayeySoilKphi_kN_per_m_pow_n_plus_2),
      pascal_from_kPa(kClayeySoilCohesion_kPa), radian_from_degree(kClayeySoilFrictionAngle_deg),
      metre_from_cm(kClayeySoilShearModulus_cm),
      kg_per_m3_from_g_per_cm3(kClayeySoilDensity_g_per_cm3));
  return {"wong_clayey_soil", "Clayey soil (Thailand), 38 % moisture",
          "J. Y. Wong, Theory of Ground Vehicles, 4th ed., Wiley, 2008, ch. 2, table of Bekker "
          "terrain values, row 'Clayey soil (Thailand), 38 % moisture': n 0.5, k_c 13.19 "
          "kN/m^(n+1), k_phi 692.15 kN/m^(n+2), c 4.14 kPa, phi 13 deg. Book not read here: "
          "values cross-checked against an independent public reuse citing Wong 2008. "
          "K = 1.0 cm (K_x = K_y) and rho = 1.8 g/cm^3 ASSUMED (not in the table); a0, a1 = "
          "model defaults.",
          soil};
}

// ============================================================================================
// Lunar soil, Apollo-era "nominal" Bekker set (Lunar Sourcebook ch. 9).
// ============================================================================================
namespace lunar {
constexpr double kSinkageExponent = 1.0;
constexpr double kKc_kN_per_m_pow_n_plus_1 = 1.4;
constexpr double kKphi_kN_per_m_pow_n_plus_2 = 820.0;
constexpr double kCohesion_kPa = 0.17;
/// 35 deg is the angle quoted with c = 0.17 kPa for this set by both secondary sources found.
constexpr double kFrictionAngle_deg = 35.0;
/// 1.8 cm as usually quoted (one secondary source gives 1.78 cm = 0.7 in).
constexpr double kShearModulus_cm = 1.8;
/// ASSUMED: representative bulk density of the upper ~30 cm of lunar regolith.
constexpr double kDensity_g_per_cm3 = 1.6;
}  // namespace lunar

BuiltinSoil lunar_nominal_soil() {
  SoilParameters soil = base_parameters(
      lunar::kSinkageExponent, kc_from_kN_per_m(lunar::kKc_kN_per_m_pow_n_plus_1),
      kphi_from_kN_per_m(lunar::kKphi_kN_per_m_pow_n_plus_2),
      pascal_from_kPa(lunar::kCohesion_kPa), radian_from_degree(lunar::kFrictionAngle_deg),
      metre_from_cm(lunar::kShearModulus_cm), kg_per_m3_from_g_per_cm3(lunar::kDensity_g_per_cm3));
  return {"lunar_nominal_soil",
          "Apollo-era nominal lunar soil for vehicle trafficability (real regolith, not a "
          "simulant)",
          "W. D. Carrier III, G. R. Olhoeft, W. Mendell, \"Physical properties of the lunar "
          "surface\", ch. 9 of G. H. Heiken, D. T. Vaniman, B. M. French (eds.), Lunar "
          "Sourcebook, Cambridge Univ. Press, 1991 (trafficability section; values after the "
          "Lunar Roving Vehicle studies of Costes et al.). Not read here: n 1, k_c 1.4 "
          "kN/m^(n+1), k_phi 820 kN/m^(n+2), c 0.17 kPa, phi 35 deg cross-checked against two "
          "independent secondary uses (one citing Richter et al., EPSC 2006). K = 1.8 cm as "
          "commonly quoted (one source: 1.78 cm); K_x = K_y. rho = 1.6 g/cm^3 ASSUMED. NOTE: "
          "phi = 46 deg is sometimes paired with this set; it is the Sourcebook's in-situ "
          "strength for deeper regolith, not the trafficability value. RCAST Table 2 uses the "
          "same k_c, k_phi and c.",
          soil};
}

// ============================================================================================
// Ishigami et al. 2007 (J. Field Robotics) lunar regolith simulant set.
// ============================================================================================
namespace ishigami2007 {
constexpr double kSinkageExponent = 1.0;
constexpr double kKc_N_per_m_pow_n_plus_1 = 1.37e3;
constexpr double kKphi_N_per_m_pow_n_plus_2 = 8.14e5;
constexpr double kCohesion_kPa = 0.8;
constexpr double kFrictionAngle_deg = 37.2;
/// The paper makes K depend on slip angle beta [rad]: K_x = 0.043 beta + 0.036 m,
/// K_y = 0.020 beta + 0.013 m; the beta = 0 intercepts are used (the struct holds constants).
constexpr double kShearModulusAtZeroSlipAngle_m = 0.036;
constexpr double kLateralShearModulusAtZeroSlipAngle_m = 0.013;
constexpr double kDensity_g_per_cm3 = 1.6;
}  // namespace ishigami2007

BuiltinSoil ishigami2007_regolith_simulant() {
  using namespace ishigami2007;
  SoilParameters soil = base_parameters(
      kSinkageExponent, kKc_N_per_m_pow_n_plus_1, kKphi_N_per_m_pow_n_plus_2,
      pascal_from_kPa(kCohesion_kPa), radian_from_degree(kFrictionAngle_deg),
      kShearModulusAtZeroSlipAngle_m, kg_per_m3_from_g_per_cm3(kDensity_g_per_cm3));
  soil.lateral_shear_modulus_m = kLateralShearModulusAtZeroSlipAngle_m;
  return {"ishigami2007_regolith_simulant",
          "Lunar regolith simulant of the Tohoku single-wheel and four-wheel rover tests",
          "G. Ishigami, A. Miwa, K. Nagatani, K. Yoshida, \"Terramechanics-based model for "
          "steering maneuver of planetary exploration rovers on loose soil\", J. Field "
          "Robotics 24(3) (2007) 233-250, soil parameter table. Paper not read here: values "
          "taken from two independent public reimplementations of this paper that agree (rho "
          "1.6e3 kg/m^3, c 0.8 kPa, phi 37.2 deg, X_c 26.4 deg = 45 - phi/2, k_c 1.37e3, "
          "k_phi 8.14e5, n 1.0, a0 0.40, a1 0.15, K_x = 0.043 beta + 0.036 m, K_y = 0.020 beta "
          "+ 0.013 m). K_x, K_y here are the beta = 0 values. This is NOT Toyoura sand.",
          soil};
}

// ============================================================================================
// Toyoura standard sand, Ishigami's Reece-form parameters.
// ============================================================================================
namespace toyoura {
constexpr double kSinkageExponent = 1.703;
/// Reece's dimensionless moduli as written in the source file: k'_c = 0 and
/// k'_phi = 1203.54 / g_n (the file divides by standard gravity).
constexpr double kReeceKphiNumerator = 1203.54;
constexpr double kCohesion_kPa = 0.0;
constexpr double kFrictionAngle_deg = 38.0;
constexpr double kShearModulus_m = 0.028329167;
constexpr double kDensity_g_per_cm3 = 1.49;
/// Wheel width of the same source file; the Reece -> Bekker k_phi equivalence is exact here.
constexpr double kReferenceWheelWidth_m = 0.100;
/// Reece k'_c = 0, so the Bekker k_c is 0 at every width.
constexpr double kKc_N_per_m_pow_n_plus_1 = 0.0;
}  // namespace toyoura

BuiltinSoil toyoura_sand() {
  using namespace toyoura;
  const double density_kg_m3 = kg_per_m3_from_g_per_cm3(kDensity_g_per_cm3);
  const double k_phi_reece = kReeceKphiNumerator / kStandardGravity_m_s2;
  SoilParameters soil = base_parameters(
      kSinkageExponent, kKc_N_per_m_pow_n_plus_1,
      bekker_kphi_from_reece(k_phi_reece, kSinkageExponent, density_kg_m3 * kStandardGravity_m_s2,
                             kReferenceWheelWidth_m),
      pascal_from_kPa(kCohesion_kPa), radian_from_degree(kFrictionAngle_deg), kShearModulus_m,
      density_kg_m3);
  return {"toyoura_sand",
          "Toyoura standard sand (Japanese reference silica sand), loose, dry - UNVERIFIED set",
          "UNVERIFIED, no peer-reviewed table found: values from G. Ishigami's terramechanics "
          "code header 'Toyoura sand definition file, g.ishigami [2007.11] -> [2012.11]' (public "
          "GitHub file; repository not identified): n 1.703, Reece k'_c 0, k'_phi 1203.54/g, "
          "c 0, phi 38 deg, K 0.028329167 m, rho 1.49 g/cm^3, a0 0.40, a1 0.15, wheel width "
          "0.100 m. The source uses Reece's law p = (c k'_c + gamma b k'_phi)(z/b)^n; k_phi here "
          "is its Bekker equivalent gamma k'_phi b^(1-n) at b = 0.100 m (exact only for that "
          "width; at width b the source's law gives (b/0.1)^(-0.703) times the Bekker "
          "pressure). K_x = K_y. The "
          "commonly quoted 'Ishigami 2007 J. Field Robotics' soil set is a lunar regolith "
          "simulant, see ishigami2007_regolith_simulant.",
          soil};
}

constexpr std::size_t kBuiltinSoilCount = 12;

std::array<BuiltinSoil, kBuiltinSoilCount> make_builtin_soils() {
  return {cloddy(),
          mixed_drift_cloddy(),
          mit_dry_sand_measured(),
          mit_dry_sand_tuned(),
          cmu_sand(),
          es3_sand(),
          wong_dry_sand(),
          wong_sandy_loam(),
          wong_clayey_soil(),
          lunar_nominal_soil(),
          ishigami2007_regolith_simulant(),
          toyoura_sand()};
}

}  // namespace

std::span<const BuiltinSoil> builtin_soils() {
  // Function-local immutable table, built once on first use (thread-safe initialisation).
  static const std::array<BuiltinSoil, kBuiltinSoilCount> kTable = make_builtin_soils();
  return kTable;
}

const BuiltinSoil* find_builtin_soil(std::string_view name) {
  for (const BuiltinSoil& soil : builtin_soils()) {
    if (soil.name == name) return &soil;
  }
  return nullptr;
}

}  // namespace roverlab::terramechanics
