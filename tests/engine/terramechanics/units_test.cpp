// Tests of engine/terramechanics/units.hpp: literature units -> SI (docs/model.md §1).
#include "engine/terramechanics/units.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>

namespace roverlab::terramechanics {
namespace {

// A power of 100 computed by std::pow agrees with the same power of 10 to a few ulps; 1e-9
// relative (the brief's requirement) leaves six orders of magnitude of margin.
constexpr double kPowerLawRelativeTolerance = 1e-9;
// A round trip through two std::pow calls loses a few ulps; 1e-12 relative is ~1e4 ulps.
constexpr double kRoundTripRelativeTolerance = 1e-12;

// Sinkage exponents spanning the built-in soils (Wong clay 0.5 ... Toyoura 1.703).
constexpr std::array<double, 6> kExponents = {0.5, 0.7, 1.0, 1.1, 1.328, 1.703};

double relative_error(double value, double expected) {
  return std::abs(value - expected) / std::abs(expected);
}

TEST(BekkerModuli, KcFromNPerCmScalesBy100PowNPlus1) {
  // docs/model.md §1 example: 0.65 N/cm^(n+1) with n = 1.1 is 0.65 * 100^2.1 = 0.65 * 10^4.2.
  const double k_c = bekker_kc_from_N_per_cm(0.65, 1.1);
  EXPECT_LT(relative_error(k_c, 0.65 * std::pow(10.0, 4.2)), kPowerLawRelativeTolerance);
  // Independent decimal value: 0.65 * 10^4.2 = 10301.805750997...
  EXPECT_LT(relative_error(k_c, 10301.805750997), kPowerLawRelativeTolerance);
}

TEST(BekkerModuli, KphiFromNPerCmScalesBy100PowNPlus2) {
  // RCAST Table 4: 1.80 N/cm^(n+2) with n = 1.1 is 1.80 * 100^3.1 = 1.80 * 10^6.2.
  const double k_phi = bekker_kphi_from_N_per_cm(1.80, 1.1);
  EXPECT_LT(relative_error(k_phi, 1.80 * std::pow(10.0, 6.2)), kPowerLawRelativeTolerance);
}

TEST(BekkerModuli, IntegerExponentGivesExactPowersOfTen) {
  // n = 1 (RCAST Table 2): k_c in N/cm^2 -> N/m^2 is x 1e4, k_phi in N/cm^3 -> N/m^3 is x 1e6.
  EXPECT_DOUBLE_EQ(bekker_kc_from_N_per_cm(0.14, 1.0), 1400.0);
  EXPECT_DOUBLE_EQ(bekker_kphi_from_N_per_cm(0.82, 1.0), 820000.0);
}

TEST(BekkerModuli, RoundTripThroughNPerCmIsIdentity) {
  for (const double n : kExponents) {
    for (const double value : {-172281.0, 0.99e3, 1.0, 9373028.0}) {
      EXPECT_LT(relative_error(bekker_kc_from_N_per_cm(bekker_kc_to_N_per_cm(value, n), n), value),
                kRoundTripRelativeTolerance)
          << "n = " << n;
      EXPECT_LT(
          relative_error(bekker_kphi_from_N_per_cm(bekker_kphi_to_N_per_cm(value, n), n), value),
          kRoundTripRelativeTolerance)
          << "n = " << n;
    }
  }
}

TEST(BekkerModuli, PressureIsIndependentOfTheLengthUnit) {
  // p = (k_c/b + k_phi) z^n must be the same pressure whether evaluated in cm or in m.
  constexpr double kKc_N_per_cm = 0.65;
  constexpr double kKphi_N_per_cm = 3.35;
  constexpr double kWidth_cm = 10.0;
  constexpr double kSinkage_cm = 2.0;
  for (const double n : kExponents) {
    const double pressure_N_per_cm2 =
        (kKc_N_per_cm / kWidth_cm + kKphi_N_per_cm) * std::pow(kSinkage_cm, n);
    const double pressure_Pa =
        (bekker_kc_from_N_per_cm(kKc_N_per_cm, n) / metre_from_cm(kWidth_cm) +
         bekker_kphi_from_N_per_cm(kKphi_N_per_cm, n)) *
        std::pow(metre_from_cm(kSinkage_cm), n);
    EXPECT_LT(relative_error(pressure_Pa, pascal_from_N_per_cm2(pressure_N_per_cm2)),
              kRoundTripRelativeTolerance)
        << "n = " << n;
  }
}

TEST(BekkerModuli, KiloNewtonPerMetreModuliScaleByOneThousand) {
  // Wong's dry sand (LLL): k_c 0.99 kN/m^(n+1), k_phi 1528.43 kN/m^(n+2).
  EXPECT_DOUBLE_EQ(kc_from_kN_per_m(0.99), 990.0);
  EXPECT_DOUBLE_EQ(kphi_from_kN_per_m(1528.43), 1528430.0);
  static_assert(kc_from_kN_per_m(1.0) == 1000.0);
  static_assert(kphi_from_kN_per_m(-2.0) == -2000.0);
}

TEST(BekkerModuli, ReeceFrictionalTermMatchesBekkerAtTheReferenceWidth) {
  // Reece: p = gamma b k'_phi (z/b)^n; Bekker: p = k_phi z^n with k_phi from the conversion.
  constexpr double kReeceKphi = 122.7;
  constexpr double kUnitWeight_N_m3 = 1490.0 * kStandardGravity_m_s2;
  constexpr double kReferenceWidth_m = 0.1;
  constexpr double kSinkage_m = 0.02;
  for (const double n : kExponents) {
    const double k_phi = bekker_kphi_from_reece(kReeceKphi, n, kUnitWeight_N_m3, kReferenceWidth_m);
    const double reece_Pa = kUnitWeight_N_m3 * kReferenceWidth_m * kReeceKphi *
                            std::pow(kSinkage_m / kReferenceWidth_m, n);
    EXPECT_LT(relative_error(k_phi * std::pow(kSinkage_m, n), reece_Pa),
              kRoundTripRelativeTolerance)
        << "n = " << n;
  }
  // For n = 1 the Reece and Bekker frictional terms agree at every width: k_phi = gamma k'_phi.
  EXPECT_DOUBLE_EQ(bekker_kphi_from_reece(kReeceKphi, 1.0, kUnitWeight_N_m3, 0.37),
                   kUnitWeight_N_m3 * kReeceKphi);
}

TEST(LinearUnits, StressConversions) {
  EXPECT_DOUBLE_EQ(pascal_from_kPa(1.04), 1040.0);
  EXPECT_DOUBLE_EQ(pascal_from_N_per_cm2(0.017), 170.0);
  static_assert(pascal_from_kPa(2.0) == 2000.0);
  static_assert(pascal_from_N_per_cm2(1.0) == 1.0e4);
}

TEST(LinearUnits, LengthConversions) {
  EXPECT_DOUBLE_EQ(metre_from_cm(1.6), 0.016);
  EXPECT_DOUBLE_EQ(metre_from_cm(0.16), 0.0016);
  EXPECT_DOUBLE_EQ(metre_from_mm(58.0), 0.058);
  static_assert(metre_from_cm(100.0) == 1.0);
  static_assert(metre_from_mm(1000.0) == 1.0);
}

TEST(LinearUnits, AngleConversionsAndRoundTrip) {
  EXPECT_DOUBLE_EQ(radian_from_degree(180.0), std::numbers::pi);
  EXPECT_DOUBLE_EQ(radian_from_degree(90.0), std::numbers::pi / 2.0);
  EXPECT_DOUBLE_EQ(degree_from_radian(std::numbers::pi / 4.0), 45.0);
  for (const double angle_deg : {0.0, 13.0, 28.0, 29.0, 32.0, 33.1, 37.2, 38.0, 89.9}) {
    EXPECT_NEAR(degree_from_radian(radian_from_degree(angle_deg)), angle_deg,
                kRoundTripRelativeTolerance * 90.0);
  }
}

TEST(LinearUnits, DensityAndStiffnessConversions) {
  EXPECT_DOUBLE_EQ(kg_per_m3_from_g_per_cm3(1.605), 1605.0);
  EXPECT_DOUBLE_EQ(kg_per_m3_from_g_per_cm3(1.33), 1330.0);
  // RCAST Table 4 soil stiffness c_B = 1500 N/cm^3 = 1.5e9 N/m^3.
  EXPECT_DOUBLE_EQ(N_per_m3_from_N_per_cm3(1500.0), 1.5e9);
  static_assert(N_per_m3_from_N_per_cm3(1.0) == 1.0e6);
}

TEST(LinearUnits, NotANumberPropagates) {
  // Conversions do not validate; a NaN (an unset soil field) stays NaN for validation to catch.
  const double nan = std::nan("");
  EXPECT_TRUE(std::isnan(bekker_kc_from_N_per_cm(nan, 1.1)));
  EXPECT_TRUE(std::isnan(bekker_kphi_from_N_per_cm(1.0, nan)));
  EXPECT_TRUE(std::isnan(pascal_from_kPa(nan)));
}

}  // namespace
}  // namespace roverlab::terramechanics
