// Baseline wheel–soil law (docs/model.md §1, §3; Wong & Reece 1967 with Janosi–Hanamoto shear):
// closed-form and limit checks, symmetry, direction and sign of the forces, and the slip-ratio
// definitions of docs/model.md §1.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "engine/terramechanics/constants.hpp"
#include "engine/terramechanics/effects.hpp"
#include "engine/terramechanics/quadrature.hpp"
#include "engine/terramechanics/quasi_static.hpp"
#include "engine/terramechanics/soil.hpp"
#include "engine/terramechanics/wheel.hpp"
#include "engine/terramechanics/wheel_soil.hpp"
#include "test_fixtures.hpp"

namespace roverlab::terramechanics {
namespace {

using test::smooth_wheel;
using test::table4_sand;

// Shear-free soil: tan(phi) = 1e-9 and c = 0 bound |tau| <= 1e-9 sigma, so the shear terms are
// <= ~1e-9 of F_z; 1e-8 leaves a 10x margin and is still far below any physical force.
constexpr double kNoShearFrictionAngle_rad = 1e-9;
constexpr double kNoShearRelativeTolerance = 1e-8;
// A Janosi–Hanamoto modulus so large that (1 - exp(-j/K)) ~ j/K ~ 1e-10: shear ~0 for any phi.
constexpr double kHugeShearModulus_m = 1e9;
// Closed form at n = 1: the integrand is entire, so Gauss–Legendre converges geometrically;
// with the engine's endpoint clustering theta = theta_outer + span t^2 the integrand in t is
// t cos(a + b t^2)-like (the map doubles the polynomial degree), and the default rule leaves
// ~1e-11 relative (seen: 1.5e-11 at lambda = 0.3, z = r/2). 1e-9 keeps a ~70x margin and is
// still six orders below the 0.1 % target, while a formula error (a wrong power of r, a wrong
// theta_eq map, a wrong sign) would show at 1e-3 or more.
constexpr double kClosedFormRelativeTolerance = 1e-9;
// Slip-ratio round trips: a few floating-point operations on O(1) numbers.
constexpr double kSlipRoundTripTolerance = 1e-14;
// Rim speed back from slip: omega r = v / (1 - s) amplifies rounding by 1/(1 - s) = 100 at
// s = 0.99, so 1e-12 relative (100x a few ulps) is the honest bound.
constexpr double kRimSpeedRoundTripRelativeTolerance = 1e-12;

// A soil that carries normal stress only.
SoilParameters shear_free_soil(double n) {
  SoilParameters soil = table4_sand();
  soil.n = n;
  soil.k_c = 1.4e3;
  soil.k_phi = 820e3;
  soil.friction_angle_rad = kNoShearFrictionAngle_rad;
  soil.shear_modulus_m = kHugeShearModulus_m;
  soil.lateral_shear_modulus_m = kHugeShearModulus_m;
  soil.adhesion_limit = std::numeric_limits<double>::infinity();
  return soil;
}

WheelSoilForces evaluate(const WheelGeometry& wheel, const SoilParameters& soil, double sinkage_m,
                         double slip, double slip_angle_rad = 0.0,
                         const EffectSet& effects = EffectSet{}) {
  const GaussLegendreRule rule(kDefaultNodesPerRegion);
  ContactState state{};
  state.sinkage_m = sinkage_m;
  state.slip = slip;
  state.slip_angle_rad = slip_angle_rad;
  return evaluate_wheel_soil(wheel, soil, effects, state, SoilMemory{}, rule);
}

void expect_all_forces_zero(const WheelSoilForces& f) {
  EXPECT_EQ(f.normal_force_N, 0.0);
  EXPECT_EQ(f.drawbar_pull_N, 0.0);
  EXPECT_EQ(f.resisting_torque_Nm, 0.0);
  EXPECT_EQ(f.lateral_force_N, 0.0);
  EXPECT_EQ(f.thrust_N, 0.0);
  EXPECT_EQ(f.compaction_resistance_N, 0.0);
  EXPECT_EQ(f.bulldozing_resistance_N, 0.0);
  EXPECT_EQ(f.rolling_resistance_N, 0.0);
  EXPECT_EQ(f.side_wall_force_N, 0.0);
}

// --- limits ------------------------------------------------------------------------------

TEST(WheelSoilBaseline, ZeroSinkageGivesNoForce) {
  const WheelSoilForces f = evaluate(smooth_wheel(), table4_sand(), 0.0, 0.3);
  expect_all_forces_zero(f);
  EXPECT_EQ(f.status, ContactStatus::ok);
}

TEST(WheelSoilBaseline, NaNSinkageIsNotInContact) {
  const WheelSoilForces f =
      evaluate(smooth_wheel(), table4_sand(), std::numeric_limits<double>::quiet_NaN(), 0.3);
  expect_all_forces_zero(f);
  EXPECT_EQ(f.entry_angle_rad, 0.0);
  EXPECT_EQ(f.status, ContactStatus::ok);
}

TEST(WheelSoilBaseline, SinkageAtOrBeyondAxleIsFlagged) {
  const WheelGeometry wheel = smooth_wheel();
  const WheelSoilForces below = evaluate(wheel, table4_sand(), 0.99 * wheel.radius_m, 0.3);
  EXPECT_EQ(below.status, ContactStatus::ok);
  const WheelSoilForces at_axle = evaluate(wheel, table4_sand(), wheel.radius_m, 0.3);
  EXPECT_EQ(at_axle.status, ContactStatus::sinkage_beyond_axle);
  const WheelSoilForces beyond = evaluate(wheel, table4_sand(), 1.5 * wheel.radius_m, 0.3);
  EXPECT_EQ(beyond.status, ContactStatus::sinkage_beyond_axle);
  // Documented: the forces are those at z = r.
  EXPECT_EQ(beyond.normal_force_N, at_axle.normal_force_N);
  EXPECT_EQ(beyond.drawbar_pull_N, at_axle.drawbar_pull_N);
  EXPECT_EQ(beyond.resisting_torque_Nm, at_axle.resisting_torque_Nm);
  EXPECT_NEAR(beyond.entry_angle_rad, std::numbers::pi / 2.0, 1e-15);
}

TEST(WheelSoilBaseline, WithoutShearDrawbarPullIsMinusCompactionResistance) {
  const WheelGeometry wheel = smooth_wheel();
  for (const double n : {0.5, 1.0, 1.3}) {
    SoilParameters soil = shear_free_soil(n);
    soil.shear_modulus_m = 0.015;  // shear displacement mobilises fully; only tan(phi) ~ 0
    for (const double z_fraction : {0.02, 0.2, 0.5}) {
      for (const double slip : {-0.6, 0.0, 0.3, 0.9}) {
        const WheelSoilForces f = evaluate(wheel, soil, z_fraction * wheel.radius_m, slip);
        const double scale_N = f.normal_force_N;
        ASSERT_GT(scale_N, 0.0);
        EXPECT_GT(f.compaction_resistance_N, 0.0);
        EXPECT_NEAR(f.drawbar_pull_N, -f.compaction_resistance_N,
                    kNoShearRelativeTolerance * scale_N)
            << "n=" << n << " z/r=" << z_fraction << " s=" << slip;
        EXPECT_NEAR(f.resisting_torque_Nm, 0.0,
                    kNoShearRelativeTolerance * scale_N * wheel.radius_m);
      }
    }
  }
}

// Closed form at n = 1 without shear. sigma = k r (cos theta_eq - cos theta_f) with
// theta_eq = theta in front of theta_m and theta_eq = A + B theta behind it (docs/model.md §3:
// B = -(theta_f - theta_m)/(theta_m - theta_r), A = theta_f - B theta_r). Then
//   F_z = r^2 b k [ ∫_{theta_m}^{theta_f} (cos^2 t - cos t_f cos t) dt
//                 + ∫_{theta_r}^{theta_m} (cos(A + B t) cos t - cos t_f cos t) dt ]
//   with ∫ cos^2 t = t/2 + sin(2t)/4 and
//        ∫ cos(A + B t) cos t = [sin(A + (B-1) t)/(B-1) + sin(A + (B+1) t)/(B+1)] / 2,
//   and the compaction resistance R_c = r^2 b k ∫ (cos theta_eq - cos t_f) sin t dt with
//        ∫ cos t sin t = sin^2 t / 2,  ∫ -cos t_f sin t = cos t_f cos t,
//        ∫ cos(A + B t) sin t = [cos(A + (B-1) t)/(B-1) - cos(A + (B+1) t)/(B+1)] / 2.
struct ClosedForm {
  double normal_force_N;
  double compaction_resistance_N;
};
ClosedForm closed_form_n1(const WheelGeometry& wheel, const SoilParameters& soil,
                          double sinkage_m, double slip) {
  const double r = wheel.radius_m;
  const double b = wheel.width_m;
  const double k = soil.k_c / b + soil.k_phi;
  const double tf = std::acos(1.0 - sinkage_m / r);
  const double tr =
      soil.rebound_ratio > 0.0 ? -std::acos(1.0 - soil.rebound_ratio * sinkage_m / r) : 0.0;
  const double tm = (soil.a0 + soil.a1 * slip) * tf;
  const double cf = std::cos(tf);
  const double B = -(tf - tm) / (tm - tr);
  const double A = tf - B * tr;

  auto cos2 = [](double t) { return t / 2.0 + std::sin(2.0 * t) / 4.0; };
  auto cos_lin_cos = [&](double t) {  // ∫ cos(A + B t) cos t dt (B != +-1 on the test points)
    return 0.5 * (std::sin(A + (B - 1.0) * t) / (B - 1.0) + std::sin(A + (B + 1.0) * t) / (B + 1.0));
  };
  auto cos_lin_sin = [&](double t) {  // ∫ cos(A + B t) sin t dt
    return 0.5 * (std::cos(A + (B - 1.0) * t) / (B - 1.0) - std::cos(A + (B + 1.0) * t) / (B + 1.0));
  };
  const double front_z = (cos2(tf) - cos2(tm)) - cf * (std::sin(tf) - std::sin(tm));
  const double rear_z = (cos_lin_cos(tm) - cos_lin_cos(tr)) - cf * (std::sin(tm) - std::sin(tr));
  const double front_x = (0.5 * std::pow(std::sin(tf), 2) + cf * std::cos(tf)) -
                         (0.5 * std::pow(std::sin(tm), 2) + cf * std::cos(tm));
  const double rear_x =
      (cos_lin_sin(tm) - cos_lin_sin(tr)) + cf * (std::cos(tm) - std::cos(tr));
  const double scale = r * r * b * k;
  return {scale * (front_z + rear_z), scale * (front_x + rear_x)};
}

TEST(WheelSoilBaseline, LinearSoilWithoutShearMatchesClosedForm) {
  const WheelGeometry wheel = smooth_wheel();
  for (const double rebound : {0.0, 0.3}) {
    SoilParameters soil = shear_free_soil(1.0);
    soil.rebound_ratio = rebound;
    for (const double z_fraction : {0.05, 0.2, 0.5}) {
      for (const double slip : {0.0, 0.2, 0.9}) {  // B = -1 (theta_m at mid-arc) is not hit
        const double z = z_fraction * wheel.radius_m;
        const ClosedForm exact = closed_form_n1(wheel, soil, z, slip);
        const WheelSoilForces f = evaluate(wheel, soil, z, slip);
        EXPECT_NEAR(f.normal_force_N, exact.normal_force_N,
                    kClosedFormRelativeTolerance * exact.normal_force_N)
            << "lambda=" << rebound << " z/r=" << z_fraction << " s=" << slip;
        EXPECT_NEAR(f.compaction_resistance_N, exact.compaction_resistance_N,
                    kClosedFormRelativeTolerance * exact.normal_force_N)
            << "lambda=" << rebound << " z/r=" << z_fraction << " s=" << slip;
        EXPECT_NEAR(f.drawbar_pull_N, -exact.compaction_resistance_N,
                    kClosedFormRelativeTolerance * exact.normal_force_N);
      }
    }
  }
}

// --- symmetry ----------------------------------------------------------------------------

TEST(WheelSoilBaseline, NoLateralForceAtZeroSlipAngle) {
  const WheelGeometry wheel = smooth_wheel();
  EffectSet lateral_on{};
  lateral_on.lateral.enabled = true;
  for (const double slip : {-0.5, 0.0, 0.3, 0.9}) {
    EXPECT_EQ(evaluate(wheel, table4_sand(), 0.02, slip).lateral_force_N, 0.0);
    EXPECT_EQ(evaluate(wheel, table4_sand(), 0.02, slip, 0.0, lateral_on).lateral_force_N, 0.0);
  }
}

// --- direction ---------------------------------------------------------------------------

constexpr double kTestLoad_N = 60.0;

// DP rises with slip at a fixed sinkage and at a fixed load. The torque rises with slip at a
// fixed load; at a fixed sinkage it need not at high slip: once |j_x| >> K the shear is
// saturated (tau = mu sigma) and T ~ ∫ sigma, which falls as theta_m = (a0 + a1 s) theta_f moves
// forward, so the torque check is the fixed-load one (the physical experiment).
TEST(WheelSoilBaseline, DrawbarPullAndTorqueIncreaseWithSlipInSand) {
  const WheelGeometry wheel = smooth_wheel();
  const SoilParameters soil = table4_sand();
  const GaussLegendreRule rule(kDefaultNodesPerRegion);
  std::vector<double> slips;
  for (int i = 0; i <= 20; ++i) slips.push_back(0.05 * i);
  // At a fixed sinkage.
  for (const double z : {0.005, 0.02, 0.05}) {
    double previous_dp = -std::numeric_limits<double>::infinity();
    for (const double slip : slips) {
      const WheelSoilForces f = evaluate(wheel, soil, z, slip);
      EXPECT_GT(f.drawbar_pull_N, previous_dp) << "z=" << z << " s=" << slip;
      previous_dp = f.drawbar_pull_N;
    }
  }
  // At a fixed load (quasi-static: the sinkage follows the slip).
  double previous_dp = -std::numeric_limits<double>::infinity();
  double previous_torque = -std::numeric_limits<double>::infinity();
  for (const double slip : slips) {
    const QuasiStaticResult q =
        solve_quasi_static(wheel, soil, EffectSet{}, slip, 0.0, kTestLoad_N, SoilMemory{}, rule);
    ASSERT_EQ(q.status, QuasiStaticStatus::ok);
    EXPECT_GT(q.forces.drawbar_pull_N, previous_dp) << "s=" << slip;
    EXPECT_GT(q.forces.resisting_torque_Nm, previous_torque) << "s=" << slip;
    previous_dp = q.forces.drawbar_pull_N;
    previous_torque = q.forces.resisting_torque_Nm;
  }
}

TEST(WheelSoilBaseline, NormalForceIncreasesWithSinkage) {
  const WheelGeometry wheel = smooth_wheel();
  for (const double slip : {-0.5, 0.0, 0.3, 0.9}) {
    double previous = 0.0;
    for (int i = 1; i <= 40; ++i) {
      const double z = 0.02 * i * wheel.radius_m;  // up to 0.8 r
      const double fz = evaluate(wheel, table4_sand(), z, slip).normal_force_N;
      EXPECT_GT(fz, previous) << "s=" << slip << " z=" << z;
      previous = fz;
    }
  }
}

// --- sign --------------------------------------------------------------------------------

// DP < 0 in skid. T < 0 wherever j_x <= 0 on the whole arc, i.e. (1 - s) cos(theta_f) >= 1
// (then dj_x/dtheta = r((1 - s) cos theta - 1) >= 0 and j_x(theta_f) = 0). Outside that (a
// mild skid at a deep sinkage, e.g. s = -0.3 at z = r/2) docs/model.md §3 puts j_x > 0 near
// the entry and the torque may stay positive: that is the model, not checked here.
TEST(WheelSoilBaseline, SkidGivesNegativeDrawbarPullAndTorque) {
  const WheelGeometry wheel = smooth_wheel();
  int torque_points = 0;
  for (const double z : {0.002, 0.005, 0.02, 0.05}) {
    for (const double slip : {-1.0, -0.7, -0.5, -0.3, -0.1, -0.02}) {
      const WheelSoilForces f = evaluate(wheel, table4_sand(), z, slip);
      EXPECT_LT(f.drawbar_pull_N, 0.0) << "z=" << z << " s=" << slip;
      if ((1.0 - slip) * std::cos(f.entry_angle_rad) >= 1.0) {
        EXPECT_LT(f.resisting_torque_Nm, 0.0) << "z=" << z << " s=" << slip;
        ++torque_points;
      }
    }
  }
  EXPECT_GE(torque_points, 8);  // the torque sign is checked on a real part of the grid
}

// --- slip ratio (docs/model.md §1) -------------------------------------------------------------

TEST(WheelSoilBaseline, SlipRatioFollowsModelDefinitions) {
  // Driving, s = 0.5: the carrier moves at half the rim speed, v = 0.5 omega r.
  EXPECT_DOUBLE_EQ(slip_ratio(0.5, 1.0), 0.5);
  EXPECT_DOUBLE_EQ(rim_speed_for_slip(0.5, 0.5), 1.0);
  // Skid, s = -0.5: the rim turns at half the carrier speed, omega r = 0.5 v.
  EXPECT_DOUBLE_EQ(slip_ratio(1.0, 0.5), -0.5);
  EXPECT_DOUBLE_EQ(rim_speed_for_slip(1.0, -0.5), 0.5);
  // Locked wheel: s = -1. Pure spinning at a standing carrier: s = 1. At rest: 0.
  EXPECT_DOUBLE_EQ(slip_ratio(1.0, 0.0), -1.0);
  EXPECT_DOUBLE_EQ(rim_speed_for_slip(1.0, -1.0), 0.0);
  EXPECT_DOUBLE_EQ(slip_ratio(0.0, 1.0), 1.0);
  EXPECT_EQ(slip_ratio(0.0, 0.0), 0.0);
  // Free rolling.
  EXPECT_EQ(slip_ratio(0.7, 0.7), 0.0);
  // s = 1 needs an infinite rim speed at a moving carrier.
  EXPECT_THROW((void)rim_speed_for_slip(1.0, 1.0), std::invalid_argument);
}

TEST(WheelSoilBaseline, SlipRatioAndRimSpeedRoundTrip) {
  for (const double carrier_m_s : {0.01, 0.05, 1.0, 3.0}) {
    for (const double slip : {-1.0, -0.7, -0.3, -1e-6, 0.0, 1e-6, 0.2, 0.5, 0.9, 0.99}) {
      const double rim_m_s = rim_speed_for_slip(carrier_m_s, slip);
      EXPECT_NEAR(slip_ratio(carrier_m_s, rim_m_s), slip, kSlipRoundTripTolerance)
          << "v=" << carrier_m_s << " s=" << slip;
      EXPECT_NEAR(rim_speed_for_slip(carrier_m_s, slip_ratio(carrier_m_s, rim_m_s)), rim_m_s,
                  kRimSpeedRoundTripRelativeTolerance * std::max(rim_m_s, carrier_m_s))
          << "v=" << carrier_m_s << " s=" << slip;
    }
  }
}

}  // namespace
}  // namespace roverlab::terramechanics
