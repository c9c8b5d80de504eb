// Tests of engine/terramechanics/builtin_soils.hpp: every built-in soil is physically usable,
// and the sets taken from a table reproduce that table after conversion to SI.
#include "engine/terramechanics/builtin_soils.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <numbers>
#include <regex>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>

#include "engine/terramechanics/units.hpp"

namespace roverlab::terramechanics {
namespace {

// Expected values below are computed independently of units.cpp (powers of ten written out);
// they agree with the built-in values to rounding, 1e-12 relative leaves ~1e4 ulps.
constexpr double kConversionRelativeTolerance = 1e-12;
// Rover wheel widths for which k_c/b + k_phi must be positive (docs/model.md §2) [m].
constexpr double kNarrowestWheelWidth_m = 0.05;
constexpr double kWheelWidthStep_m = 0.01;
constexpr int kWheelWidthCount = 26;  // 0.05, 0.06, ..., 0.30 m

const BuiltinSoil& soil_named(std::string_view name) {
  const BuiltinSoil* soil = find_builtin_soil(name);
  if (soil == nullptr) throw std::runtime_error("missing built-in soil " + std::string(name));
  return *soil;
}

double degrees(double value_deg) { return value_deg * std::numbers::pi / 180.0; }

void expect_relative(double value, double expected, const char* what) {
  EXPECT_NEAR(value, expected, std::abs(expected) * kConversionRelativeTolerance) << what;
}

TEST(BuiltinSoils, EverySoilHasPhysicalParameters) {
  ASSERT_FALSE(builtin_soils().empty());
  for (const BuiltinSoil& soil : builtin_soils()) {
    SCOPED_TRACE(std::string(soil.name));
    const SoilParameters& p = soil.parameters;
    EXPECT_TRUE(std::isfinite(p.n));
    EXPECT_GT(p.n, 0.0);
    EXPECT_TRUE(std::isfinite(p.k_c));
    EXPECT_TRUE(std::isfinite(p.k_phi));
    EXPECT_TRUE(std::isfinite(p.cohesion_Pa));
    EXPECT_GE(p.cohesion_Pa, 0.0);
    EXPECT_GT(p.friction_angle_rad, 0.0);
    EXPECT_LT(p.friction_angle_rad, std::numbers::pi / 2.0);
    EXPECT_TRUE(std::isfinite(p.shear_modulus_m));
    EXPECT_GT(p.shear_modulus_m, 0.0);
    EXPECT_TRUE(std::isfinite(p.lateral_shear_modulus_m));
    EXPECT_GT(p.lateral_shear_modulus_m, 0.0);
    EXPECT_TRUE(std::isfinite(p.density_kg_m3));
    EXPECT_GT(p.density_kg_m3, 0.0);
    EXPECT_GE(p.rebound_ratio, 0.0);
    EXPECT_LT(p.rebound_ratio, 1.0);
    EXPECT_GT(p.adhesion_limit, 0.0);
  }
}

TEST(BuiltinSoils, BekkerModulusIsPositiveForRoverWheelWidths) {
  // k_c may be negative (CMU plate fit), but k_c/b + k_phi must be > 0 for the wheel in use.
  for (const BuiltinSoil& soil : builtin_soils()) {
    for (int i = 0; i < kWheelWidthCount; ++i) {
      const double width_m = kNarrowestWheelWidth_m + i * kWheelWidthStep_m;
      EXPECT_GT(soil.parameters.k_c / width_m + soil.parameters.k_phi, 0.0)
          << soil.name << " at b = " << width_m << " m";
    }
  }
}

TEST(BuiltinSoils, StressPeakCoefficientsAreTheModelDefaults) {
  // No source used here gives other Wong-Reece coefficients (Ishigami 2007 states 0.4, 0.15).
  for (const BuiltinSoil& soil : builtin_soils()) {
    EXPECT_EQ(soil.parameters.a0, 0.4) << soil.name;
    EXPECT_EQ(soil.parameters.a1, 0.15) << soil.name;
    EXPECT_EQ(soil.parameters.rebound_ratio, 0.0) << soil.name;
  }
}

TEST(BuiltinSoils, LateralShearModulusEqualsLongitudinalUnlessTheSourceGivesKy) {
  for (const BuiltinSoil& soil : builtin_soils()) {
    if (soil.name == "ishigami2007_regolith_simulant") continue;  // the only source with K_y
    EXPECT_EQ(soil.parameters.lateral_shear_modulus_m, soil.parameters.shear_modulus_m)
        << soil.name;
  }
  const SoilParameters& ishigami = soil_named("ishigami2007_regolith_simulant").parameters;
  EXPECT_DOUBLE_EQ(ishigami.shear_modulus_m, 0.036);
  EXPECT_DOUBLE_EQ(ishigami.lateral_shear_modulus_m, 0.013);
}

TEST(BuiltinSoils, NamesAreUniqueIdentifiersWithSources) {
  std::set<std::string_view> names;
  for (const BuiltinSoil& soil : builtin_soils()) {
    EXPECT_TRUE(names.insert(soil.name).second) << "duplicate " << soil.name;
    ASSERT_FALSE(soil.name.empty());
    for (const char c : soil.name) {
      EXPECT_TRUE((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')
          << soil.name << " is not a lower-case snake-case identifier";
    }
    EXPECT_FALSE(soil.description.empty()) << soil.name;
    EXPECT_FALSE(soil.source.empty()) << soil.name;
  }
}

// `roverlab soils` prints these texts: they cite sources bibliographically or by a file of this
// repository, never by a path of some machine. A path is a '/' that starts a word (a unit such
// as N/cm^3 has the '/' inside the word); a repository file is a relative name with an extension.
TEST(BuiltinSoils, SourcesNameNoAbsolutePathAndOnlyFilesOfTheRepository) {
  const std::regex absolute_path(R"((^|[\s("'`])/[A-Za-z])");
  const std::regex repository_file(R"([A-Za-z0-9_]+(/[A-Za-z0-9_.-]+)+\.(csv|md|json|hpp|cpp))");
  int files_named = 0;
  for (const BuiltinSoil& soil : builtin_soils()) {
    for (const std::string_view view : {soil.description, soil.source}) {
      const std::string text(view);
      EXPECT_FALSE(std::regex_search(text, absolute_path)) << soil.name << ": " << text;
      for (auto it = std::sregex_iterator(text.begin(), text.end(), repository_file);
           it != std::sregex_iterator(); ++it) {
        ++files_named;
        const std::filesystem::path file = std::filesystem::path(ROVERLAB_SOURCE_DIR) / it->str();
        EXPECT_TRUE(std::filesystem::is_regular_file(file)) << soil.name << " names " << it->str();
      }
    }
  }
  EXPECT_GT(files_named, 0) << "cmu_sand names its data file";
}

TEST(BuiltinSoils, OrderIsStable) {
  constexpr std::array<std::string_view, 12> kExpectedOrder = {
      "cloddy",           "mixed_drift_cloddy", "mit_dry_sand_measured", "mit_dry_sand_tuned",
      "cmu_sand",         "es3_sand",           "wong_dry_sand",         "wong_sandy_loam",
      "wong_clayey_soil", "lunar_nominal_soil", "ishigami2007_regolith_simulant",
      "toyoura_sand"};
  const auto soils = builtin_soils();
  ASSERT_EQ(soils.size(), kExpectedOrder.size());
  for (std::size_t i = 0; i < soils.size(); ++i) EXPECT_EQ(soils[i].name, kExpectedOrder[i]);
  // The same storage on every call.
  EXPECT_EQ(builtin_soils().data(), soils.data());
}

TEST(BuiltinSoils, FindReturnsTheSoilWithThatExactName) {
  for (const BuiltinSoil& soil : builtin_soils()) EXPECT_EQ(find_builtin_soil(soil.name), &soil);
  EXPECT_EQ(find_builtin_soil("nope"), nullptr);
  EXPECT_EQ(find_builtin_soil(""), nullptr);
  EXPECT_EQ(find_builtin_soil("Cloddy"), nullptr);  // case-sensitive
  EXPECT_EQ(find_builtin_soil("cloddy "), nullptr);
}

TEST(BuiltinSoils, RcastTable2MatchesThePaperAfterConversion) {
  // n = 1: k_c 0.14 N/cm^2 = 0.14e4 N/m^2, k_phi 0.82 N/cm^3 = 0.82e6 N/m^3, K 1.6 cm.
  for (const std::string_view name : {"cloddy", "mixed_drift_cloddy"}) {
    SCOPED_TRACE(std::string(name));
    const SoilParameters& p = soil_named(name).parameters;
    EXPECT_EQ(p.n, 1.0);
    expect_relative(p.k_c, 0.14e4, "k_c");
    expect_relative(p.k_phi, 0.82e6, "k_phi");
    expect_relative(p.shear_modulus_m, 0.016, "K_x");
    expect_relative(p.lateral_shear_modulus_m, 0.016, "K_y = K_x (one K in Table 2)");
  }
  const SoilParameters& cloddy = soil_named("cloddy").parameters;
  expect_relative(cloddy.density_kg_m3, 1550.0, "rho");
  expect_relative(cloddy.friction_angle_rad, degrees(37.0), "phi");
  expect_relative(cloddy.cohesion_Pa, 170.0, "c = 0.017 N/cm^2");
  const SoilParameters& drift = soil_named("mixed_drift_cloddy").parameters;
  expect_relative(drift.density_kg_m3, 1350.0, "rho");
  expect_relative(drift.friction_angle_rad, degrees(33.1), "phi");
  expect_relative(drift.cohesion_Pa, 220.0, "c = 0.022 N/cm^2");
}

TEST(BuiltinSoils, RcastTable3MatchesThePaperAfterConversion) {
  const SoilParameters& p = soil_named("mit_dry_sand_measured").parameters;
  EXPECT_EQ(p.n, 1.1);
  expect_relative(p.k_c, 0.65 * std::pow(10.0, 4.2), "k_c = 0.65 * 100^2.1");
  expect_relative(p.k_phi, 3.35 * std::pow(10.0, 6.2), "k_phi = 3.35 * 100^3.1");
  expect_relative(p.shear_modulus_m, 0.015, "K = 1.5 cm");
  expect_relative(p.friction_angle_rad, degrees(32.0), "phi");
  expect_relative(p.density_kg_m3, 1605.0, "rho");
  EXPECT_EQ(p.cohesion_Pa, 0.0);  // not given in Table 3 -> 0
}

TEST(BuiltinSoils, RcastTable4MatchesThePaperAfterConversion) {
  const SoilParameters& p = soil_named("mit_dry_sand_tuned").parameters;
  EXPECT_EQ(p.n, 1.1);
  expect_relative(p.k_c, 0.65 * std::pow(10.0, 4.2), "k_c = 0.65 * 100^2.1");
  expect_relative(p.k_phi, 1.80 * std::pow(10.0, 6.2), "k_phi = 1.80 * 100^3.1");
  expect_relative(p.shear_modulus_m, 0.015, "K = 1.5 cm");
  expect_relative(p.lateral_shear_modulus_m, 0.015, "K_y = K_x");
  EXPECT_EQ(p.cohesion_Pa, 0.0);
  expect_relative(p.friction_angle_rad, degrees(32.0), "phi");
  expect_relative(p.density_kg_m3, 1605.0, "rho");
  expect_relative(p.damping_Ns_m, 4000.0, "b");
  expect_relative(p.stiffness_N_m3, 1500.0e6, "c_B = 1500 N/cm^3");
  EXPECT_EQ(p.adhesion_limit, 0.35);  // min(slippery 0.35, grip 1.1)
  expect_relative(p.shear_offset_m, 0.0016, "shear offset 0.16 cm");
  EXPECT_EQ(p.rolling_resistance_coefficient, 0.05);
  EXPECT_EQ(p.compaction_capability, 2.3);
}

TEST(BuiltinSoils, OnlyTheTunedTable4SetCarriesAs2tmExtras) {
  for (const BuiltinSoil& soil : builtin_soils()) {
    if (soil.name == "mit_dry_sand_tuned") continue;
    SCOPED_TRACE(std::string(soil.name));
    const SoilParameters& p = soil.parameters;
    EXPECT_TRUE(std::isinf(p.adhesion_limit));
    EXPECT_EQ(p.shear_offset_m, 0.0);
    EXPECT_TRUE(std::isnan(p.rolling_resistance_coefficient));
    EXPECT_TRUE(std::isnan(p.compaction_capability));
    EXPECT_TRUE(std::isnan(p.stiffness_N_m3));
    EXPECT_TRUE(std::isnan(p.damping_Ns_m));
  }
}

TEST(BuiltinSoils, CmuSandUsesTheLargeSandboxPlateFitExactly) {
  // data/cmu_smooth_wheel/cmu_sandbox_plate_bekker_fits.csv, row
  // "bekker_all_plates_b=plate_radius,all 9 plate tests,large": n, kc, kphi (SI in the file).
  const SoilParameters& p = soil_named("cmu_sand").parameters;
  EXPECT_EQ(p.n, 1.328);
  EXPECT_EQ(p.k_c, -172281.0);
  EXPECT_EQ(p.k_phi, 9373028.0);
  // data/cmu_smooth_wheel/SOURCE.md: bulk density 1.33 g/cm^3, angle of repose 29 deg (start).
  expect_relative(p.density_kg_m3, 1330.0, "rho");
  expect_relative(p.friction_angle_rad, degrees(29.0), "phi = angle of repose");
  EXPECT_EQ(p.cohesion_Pa, 0.0);
}

TEST(BuiltinSoils, WongTableValuesConvertFromKiloNewtons) {
  struct Row {
    std::string_view name;
    double n, k_c_kN, k_phi_kN, cohesion_kPa, friction_angle_deg;
  };
  constexpr std::array<Row, 3> kRows = {{
      {"wong_dry_sand", 1.1, 0.99, 1528.43, 1.04, 28.0},
      {"wong_sandy_loam", 0.7, 5.27, 1515.04, 1.72, 29.0},
      {"wong_clayey_soil", 0.5, 13.19, 692.15, 4.14, 13.0},
  }};
  for (const Row& row : kRows) {
    SCOPED_TRACE(std::string(row.name));
    const SoilParameters& p = soil_named(row.name).parameters;
    EXPECT_EQ(p.n, row.n);
    expect_relative(p.k_c, row.k_c_kN * 1000.0, "k_c");
    expect_relative(p.k_phi, row.k_phi_kN * 1000.0, "k_phi");
    expect_relative(p.cohesion_Pa, row.cohesion_kPa * 1000.0, "c");
    expect_relative(p.friction_angle_rad, degrees(row.friction_angle_deg), "phi");
  }
}

TEST(BuiltinSoils, ToyouraBekkerModulusReproducesReecePressureAtItsWheelWidth) {
  // Source: p = gamma b k'_phi (z/b)^n with k'_phi = 1203.54/g, gamma = 1490 kg/m^3 * g,
  // b = 0.100 m, n = 1.703; the Bekker form must give the same pressure at b = 0.1 m.
  const SoilParameters& p = soil_named("toyoura_sand").parameters;
  constexpr double kWidth_m = 0.1;
  constexpr double kSinkage_m = 0.015;
  const double reece_Pa = 1490.0 * 1203.54 * kWidth_m * std::pow(kSinkage_m / kWidth_m, 1.703);
  const double bekker_Pa = (p.k_c / kWidth_m + p.k_phi) * std::pow(kSinkage_m, p.n);
  EXPECT_NEAR(bekker_Pa, reece_Pa, reece_Pa * kConversionRelativeTolerance);
  EXPECT_EQ(p.k_c, 0.0);
}

}  // namespace
}  // namespace roverlab::terramechanics
