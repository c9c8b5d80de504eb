// Tests of the dynamic single-wheel testbed (engine/rig/single_wheel_rig.hpp, RCAST paper §3).
//
// Cross-check: at steady state the carriage rig must reproduce the quasi-static
// single wheel (docs/model.md §3), since the slider leaves the load free to find F_z = W and the
// carriage and motor impose the slip. Plus: vertical balance, the direction of DP in skid and
// of F_y with slip angle, determinism (twice, and on two threads at once), rejected input,
// the recorded failures (no equilibrium, sinkage beyond the axle) and the stop predicate.
#include <gtest/gtest.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <iostream>
#include <latch>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "engine/rig/constants.hpp"
#include "engine/rig/ode_runtime.hpp"
#include "engine/rig/single_wheel_rig.hpp"
#include "engine/terramechanics/constants.hpp"
#include "engine/terramechanics/quasi_static.hpp"

namespace roverlab::rig {
namespace {

namespace tm = roverlab::terramechanics;

constexpr double kDegToRad = std::numbers::pi / 180.0;

// Brief tolerances of the cross-check. The rig is a 1-DOF vertical system at steady state
// (carriage and motor are imposed), so the dynamic means should meet the quasi-static values to
// far better than this; the tolerances are the resolution of a testbed measurement:
// DP to 2 % of the load (the DP sensor resolution scale), sinkage and torque to 2 %.
constexpr double kDrawbarPullToleranceFractionOfLoad = 0.02;
constexpr double kSinkageRelativeTolerance = 0.02;
constexpr double kTorqueRelativeTolerance = 0.02;
// Vertical momentum over the window: mean(F_z) - W = M (dz/dt(end) - dz/dt(start)) / window
// plus the mean damper force; both vanish once settled. 0.5 % is the brief's bound.
constexpr double kVerticalBalanceRelativeTolerance = 0.005;
// The measured slip and slip angle come from ODE's constraint solution: the motor row is
// softened by CFM ~ 1e-10 and the joints drift by round-off only, so 1e-6 is a loose bound that
// still catches a wrong sign or a wrong frame (errors of order 1).
constexpr double kKinematicsTolerance = 1e-6;

struct RigCase {
  std::string name;
  tm::SoilParameters soil;
  tm::WheelGeometry wheel;
  double vertical_load_N;
};

tm::WheelGeometry wheel_of(double radius_m, double width_m) {
  tm::WheelGeometry wheel{};
  wheel.radius_m = radius_m;
  wheel.width_m = width_m;
  return wheel;
}

// RCAST paper Table 4 (MIT dry sand, tuned; c negligible), SI: k_c = 0.65 N/cm^2.1,
// k_phi = 1.8 N/cm^3.1, K = 1.5 cm, mu = 0.35.
RigCase table4_sand() {
  RigCase c{"table4_sand", {}, wheel_of(0.1, 0.06), 60.0};
  c.soil.n = 1.1;
  c.soil.k_c = 0.65 * std::pow(100.0, 2.1);
  c.soil.k_phi = 1.8 * std::pow(100.0, 3.1);
  c.soil.cohesion_Pa = 0.0;
  c.soil.friction_angle_rad = 32.0 * kDegToRad;
  c.soil.shear_modulus_m = 0.015;
  c.soil.lateral_shear_modulus_m = 0.015;
  c.soil.adhesion_limit = 0.35;
  c.soil.density_kg_m3 = 1605.0;
  return c;
}

// A CMU-like sandbox sand (plate fit with k_c < 0; k_c/b + k_phi > 0 for b = 0.05 m).
RigCase cmu_sand() {
  RigCase c{"cmu_sand", {}, wheel_of(0.0625, 0.05), 23.0};
  c.soil.n = 1.33;
  c.soil.k_c = -1.72e5;
  c.soil.k_phi = 9.37e6;
  c.soil.cohesion_Pa = 0.0;
  c.soil.friction_angle_rad = 29.0 * kDegToRad;
  c.soil.shear_modulus_m = 0.01;
  c.soil.lateral_shear_modulus_m = 0.01;
  c.soil.density_kg_m3 = 1330.0;
  return c;
}

const tm::GaussLegendreRule& default_rule() {
  static const tm::GaussLegendreRule rule(tm::kDefaultNodesPerRegion);
  return rule;
}

DynamicRigResult run(const RigCase& c, double slip, double slip_angle_rad = 0.0,
                     const tm::EffectSet& effects = {}, const DynamicRigSettings& settings = {}) {
  return run_single_wheel_rig(c.wheel, c.soil, effects, slip, slip_angle_rad, c.vertical_load_N,
                              tm::SoilMemory{}, default_rule(), settings);
}

tm::QuasiStaticResult quasi_static(const RigCase& c, double slip, double slip_angle_rad = 0.0,
                                   const tm::EffectSet& effects = {}) {
  return tm::solve_quasi_static(c.wheel, c.soil, effects, slip, slip_angle_rad,
                                c.vertical_load_N, tm::SoilMemory{}, default_rule());
}

std::uint64_t bits(double value) { return std::bit_cast<std::uint64_t>(value); }

// Every field, bit for bit (== would let -0 equal +0 and fail on NaN).
void expect_bit_identical(const DynamicRigResult& a, const DynamicRigResult& b) {
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.message, b.message);
  EXPECT_EQ(a.steps, b.steps);
  const double* pairs[][2] = {
      {&a.mean.normal_force_N, &b.mean.normal_force_N},
      {&a.mean.drawbar_pull_N, &b.mean.drawbar_pull_N},
      {&a.mean.resisting_torque_Nm, &b.mean.resisting_torque_Nm},
      {&a.mean.lateral_force_N, &b.mean.lateral_force_N},
      {&a.mean.thrust_N, &b.mean.thrust_N},
      {&a.mean.compaction_resistance_N, &b.mean.compaction_resistance_N},
      {&a.mean.bulldozing_resistance_N, &b.mean.bulldozing_resistance_N},
      {&a.mean.rolling_resistance_N, &b.mean.rolling_resistance_N},
      {&a.mean.side_wall_force_N, &b.mean.side_wall_force_N},
      {&a.mean.entry_angle_rad, &b.mean.entry_angle_rad},
      {&a.mean.exit_angle_rad, &b.mean.exit_angle_rad},
      {&a.mean.max_stress_angle_rad, &b.mean.max_stress_angle_rad},
      {&a.mean.max_normal_stress_Pa, &b.mean.max_normal_stress_Pa},
      {&a.mean_sinkage_m, &b.mean_sinkage_m},
      {&a.mean_slip, &b.mean_slip},
      {&a.mean_slip_angle_rad, &b.mean_slip_angle_rad},
      {&a.mean_motor_torque_Nm, &b.mean_motor_torque_Nm},
      {&a.mean_carriage_drawbar_pull_N, &b.mean_carriage_drawbar_pull_N},
      {&a.mean_carriage_lateral_force_N, &b.mean_carriage_lateral_force_N},
      {&a.drawbar_pull_std_N, &b.drawbar_pull_std_N},
      {&a.simulated_time_s, &b.simulated_time_s},
  };
  for (const auto& pair : pairs) {
    EXPECT_EQ(bits(*pair[0]), bits(*pair[1])) << *pair[0] << " vs " << *pair[1];
  }
}

// --- quasi-static vs dynamic ------------------------------------------------------------------

struct CrossCheckParam {
  RigCase rig;
  double slip;
};
void PrintTo(const CrossCheckParam& param, std::ostream* os) {
  *os << param.rig.name << " at slip " << param.slip;
}
std::string param_name(const testing::TestParamInfo<CrossCheckParam>& info) {
  return info.param.rig.name + "_slip_" + std::to_string(static_cast<int>(info.param.slip * 100));
}

class QuasiStaticVsDynamic : public testing::TestWithParam<CrossCheckParam> {};

TEST_P(QuasiStaticVsDynamic, SteadyStateMatchesQuasiStaticSolution) {
  const auto& [rig, slip] = GetParam();
  const tm::QuasiStaticResult qs = quasi_static(rig, slip);
  ASSERT_EQ(qs.status, tm::QuasiStaticStatus::ok);

  const auto start = std::chrono::steady_clock::now();
  const DynamicRigResult dyn = run(rig, slip);
  const double wall_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(dyn.status, RigStatus::ok) << dyn.message;

  const double w = rig.vertical_load_N;
  std::ostringstream report;
  report << std::setprecision(6) << "[rig] " << rig.name << " s=" << slip
         << "  DP qs " << qs.forces.drawbar_pull_N << " dyn " << dyn.mean.drawbar_pull_N
         << " (diff/W " << (dyn.mean.drawbar_pull_N - qs.forces.drawbar_pull_N) / w << ")"
         << "  z qs " << qs.sinkage_m << " dyn " << dyn.mean_sinkage_m << " (rel "
         << (dyn.mean_sinkage_m - qs.sinkage_m) / qs.sinkage_m << ")"
         << "  T qs " << qs.forces.resisting_torque_Nm << " dyn " << dyn.mean.resisting_torque_Nm
         << " (rel "
         << (dyn.mean.resisting_torque_Nm - qs.forces.resisting_torque_Nm) /
                qs.forces.resisting_torque_Nm
         << ")  Fz/W " << dyn.mean.normal_force_N / w << "  DP std " << dyn.drawbar_pull_std_N
         << "  slip " << dyn.mean_slip << "  motor T " << dyn.mean_motor_torque_Nm
         << "  carriage DP " << dyn.mean_carriage_drawbar_pull_N << "  wall " << wall_ms << " ms";
  std::cout << report.str() << '\n';
  RecordProperty("drawbar_pull_qs_N", std::to_string(qs.forces.drawbar_pull_N));
  RecordProperty("drawbar_pull_dynamic_N", std::to_string(dyn.mean.drawbar_pull_N));
  RecordProperty("sinkage_qs_m", std::to_string(qs.sinkage_m));
  RecordProperty("sinkage_dynamic_m", std::to_string(dyn.mean_sinkage_m));
  RecordProperty("torque_qs_Nm", std::to_string(qs.forces.resisting_torque_Nm));
  RecordProperty("torque_dynamic_Nm", std::to_string(dyn.mean.resisting_torque_Nm));
  RecordProperty("wall_ms", std::to_string(wall_ms));

  EXPECT_NEAR(dyn.mean.drawbar_pull_N, qs.forces.drawbar_pull_N,
              kDrawbarPullToleranceFractionOfLoad * w);
  EXPECT_NEAR(dyn.mean_sinkage_m, qs.sinkage_m, kSinkageRelativeTolerance * qs.sinkage_m);
  EXPECT_NEAR(dyn.mean.resisting_torque_Nm, qs.forces.resisting_torque_Nm,
              kTorqueRelativeTolerance * std::abs(qs.forces.resisting_torque_Nm));
  // The sensors (joint reactions) see the soil wrench: catches a wrong sign or frame in how the
  // wrench is applied, which the soil-side means alone cannot (carriage and motor absorb it).
  EXPECT_NEAR(dyn.mean_motor_torque_Nm, dyn.mean.resisting_torque_Nm,
              kTorqueRelativeTolerance * std::abs(dyn.mean.resisting_torque_Nm));
  EXPECT_NEAR(dyn.mean_carriage_drawbar_pull_N, dyn.mean.drawbar_pull_N,
              kDrawbarPullToleranceFractionOfLoad * w);
  EXPECT_NEAR(dyn.mean_carriage_lateral_force_N, 0.0, kDrawbarPullToleranceFractionOfLoad * w);
  // The imposed kinematics are what the rig measures (catches a motor-sign or frame error).
  EXPECT_NEAR(dyn.mean_slip, slip, kKinematicsTolerance);
  EXPECT_NEAR(dyn.mean_slip_angle_rad, 0.0, kKinematicsTolerance);
}

TEST_P(QuasiStaticVsDynamic, MeanVerticalForceEqualsLoad) {
  const auto& [rig, slip] = GetParam();
  const DynamicRigResult dyn = run(rig, slip);
  ASSERT_EQ(dyn.status, RigStatus::ok) << dyn.message;
  EXPECT_NEAR(dyn.mean.normal_force_N, rig.vertical_load_N,
              kVerticalBalanceRelativeTolerance * rig.vertical_load_N);
  // Paper §3.3 window: settle + two seconds of steps.
  const DynamicRigSettings defaults{};
  EXPECT_EQ(dyn.steps, static_cast<int>(std::lround((defaults.settle_time_s +
                                                     defaults.average_time_s) /
                                                    defaults.time_step_s)));
  EXPECT_DOUBLE_EQ(dyn.simulated_time_s, defaults.settle_time_s + defaults.average_time_s);
}

INSTANTIATE_TEST_SUITE_P(Sands, QuasiStaticVsDynamic,
                         testing::Values(CrossCheckParam{table4_sand(), 0.2},
                                         CrossCheckParam{table4_sand(), 0.4},
                                         CrossCheckParam{table4_sand(), 0.6},
                                         CrossCheckParam{cmu_sand(), 0.2},
                                         CrossCheckParam{cmu_sand(), 0.4},
                                         CrossCheckParam{cmu_sand(), 0.6}),
                         param_name);

// --- directions -------------------------------------------------------------------------------

TEST(SingleWheelRig, SkidGivesNegativeDrawbarPull) {
  const DynamicRigResult dyn = run(table4_sand(), -0.5);
  ASSERT_EQ(dyn.status, RigStatus::ok) << dyn.message;
  EXPECT_LT(dyn.mean.drawbar_pull_N, 0.0);
  EXPECT_NEAR(dyn.mean_slip, -0.5, kKinematicsTolerance);
}

// The heading yaw realises the commanded slip angle, and the side force opposes the lateral
// motion of the carrier (beta > 0: v_y > 0, so F_y < 0), matching the quasi-static F_y.
TEST(SingleWheelRig, SlipAngleGivesOpposingSideForceMatchingQuasiStatic) {
  const RigCase rig = table4_sand();
  tm::EffectSet effects{};
  effects.lateral.enabled = true;
  constexpr double kSlip = 0.2;
  const double slip_angle_rad = 10.0 * kDegToRad;
  const tm::QuasiStaticResult qs = quasi_static(rig, kSlip, slip_angle_rad, effects);
  ASSERT_EQ(qs.status, tm::QuasiStaticStatus::ok);
  const DynamicRigResult dyn = run(rig, kSlip, slip_angle_rad, effects);
  ASSERT_EQ(dyn.status, RigStatus::ok) << dyn.message;
  std::cout << std::setprecision(6) << "[rig] lateral beta=10deg s=0.2  F_y qs "
            << qs.forces.lateral_force_N << " dyn " << dyn.mean.lateral_force_N << "  DP qs "
            << qs.forces.drawbar_pull_N << " dyn " << dyn.mean.drawbar_pull_N << '\n';
  EXPECT_NEAR(dyn.mean_slip_angle_rad, slip_angle_rad, kKinematicsTolerance);
  EXPECT_NEAR(dyn.mean_slip, kSlip, kKinematicsTolerance);
  EXPECT_LT(dyn.mean.lateral_force_N, 0.0);
  EXPECT_NEAR(dyn.mean.lateral_force_N, qs.forces.lateral_force_N,
              kDrawbarPullToleranceFractionOfLoad * rig.vertical_load_N);
  EXPECT_NEAR(dyn.mean.drawbar_pull_N, qs.forces.drawbar_pull_N,
              kDrawbarPullToleranceFractionOfLoad * rig.vertical_load_N);
  EXPECT_NEAR(dyn.mean_carriage_lateral_force_N, dyn.mean.lateral_force_N,
              kDrawbarPullToleranceFractionOfLoad * rig.vertical_load_N);
  EXPECT_NEAR(dyn.mean_carriage_drawbar_pull_N, dyn.mean.drawbar_pull_N,
              kDrawbarPullToleranceFractionOfLoad * rig.vertical_load_N);
}

// --- determinism ------------------------------------------------------------------------------

TEST(SingleWheelRig, SameInputsGiveBitIdenticalResults) {
  const DynamicRigResult first = run(table4_sand(), 0.4);
  const DynamicRigResult second = run(table4_sand(), 0.4);
  ASSERT_EQ(first.status, RigStatus::ok) << first.message;
  expect_bit_identical(first, second);
}

// Two threads step their own worlds at the same time. Each runs the case several times so
// that the steps of the two worlds overlap often: a single overlapping run let the shared
// default ODE threading implementation (see ode_runtime.hpp) pass now and then before each
// world got its own; five back-to-back runs per thread made the corruption show every time.
TEST(SingleWheelRig, TwoThreadsAtOnceGiveTheSingleThreadResult) {
  constexpr int kRunsPerThread = 5;
  const DynamicRigResult reference = run(table4_sand(), 0.4);
  ASSERT_EQ(reference.status, RigStatus::ok) << reference.message;
  DynamicRigResult results[2][kRunsPerThread];
  std::latch start_together(2);
  auto worker = [&](int thread_index) {
    ensure_ode_thread_data();
    start_together.arrive_and_wait();
    for (DynamicRigResult& result : results[thread_index]) result = run(table4_sand(), 0.4);
  };
  std::thread first(worker, 0);
  std::thread second(worker, 1);
  first.join();
  second.join();
  for (const auto& thread_results : results) {
    for (const DynamicRigResult& result : thread_results) expect_bit_identical(result, reference);
  }
}

// --- input and failures -----------------------------------------------------------------------

TEST(SingleWheelRig, RejectsSlipOne) {
  try {
    (void)run(table4_sand(), 1.0);
    FAIL() << "slip 1 was accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("commanded_slip"), std::string::npos) << error.what();
  }
}

TEST(SingleWheelRig, RejectsBadSettingsListingEveryField) {
  DynamicRigSettings settings{};
  settings.wheel_mass_kg = -1.0;
  settings.damping_ratio = -0.5;
  settings.carriage_speed_m_s = 0.0;
  const std::vector<std::string> errors = settings.validate();
  EXPECT_EQ(errors.size(), 3u);
  try {
    (void)run(table4_sand(), 0.2, 0.0, {}, settings);
    FAIL() << "bad settings were accepted";
  } catch (const std::invalid_argument& error) {
    const std::string what = error.what();
    for (const char* field : {"wheel_mass_kg", "damping_ratio", "carriage_speed_m_s"}) {
      EXPECT_NE(what.find(field), std::string::npos) << what;
    }
  }
}

TEST(SingleWheelRig, LoadTheSoilCannotCarryIsRecordedAsNoEquilibrium) {
  RigCase rig = table4_sand();
  rig.vertical_load_N = 5.0e3;  // F_z at z = r is ~1 kN for this wheel
  DynamicRigResult dyn{};
  ASSERT_NO_THROW(dyn = run(rig, 0.2));
  EXPECT_EQ(dyn.status, RigStatus::no_equilibrium);
  EXPECT_NE(dyn.message.find("'wheel'"), std::string::npos) << dyn.message;
  EXPECT_NE(dyn.message.find("t = 0"), std::string::npos) << dyn.message;
  EXPECT_EQ(dyn.steps, 0);
}

// Undamped, the load dropped from z = 0 overshoots the equilibrium (to ~1.8 z_eq for
// F_z ~ z^1.6); with W at 70 % of the soil's capacity at the axle the overshoot passes z = r.
TEST(SingleWheelRig, UndampedDropPastTheAxleIsRecordedNotThrown) {
  RigCase rig = table4_sand();
  tm::ContactState at_axle{};
  at_axle.sinkage_m = 0.999 * rig.wheel.radius_m;
  at_axle.slip = 0.2;
  const double capacity_N = tm::evaluate_wheel_soil(rig.wheel, rig.soil, {}, at_axle, {},
                                                    default_rule())
                                .normal_force_N;
  rig.vertical_load_N = 0.7 * capacity_N;
  DynamicRigSettings settings{};
  settings.damping_ratio = 0.0;
  DynamicRigResult dyn{};
  ASSERT_NO_THROW(dyn = run(rig, 0.2, 0.0, {}, settings));
  EXPECT_EQ(dyn.status, RigStatus::sinkage_beyond_axle) << dyn.message;
  EXPECT_NE(dyn.message.find("'wheel'"), std::string::npos) << dyn.message;
  EXPECT_NE(dyn.message.find("t = "), std::string::npos) << dyn.message;
  EXPECT_GT(dyn.steps, 0);
  EXPECT_LT(dyn.simulated_time_s, settings.settle_time_s);
}

// The caller's stop predicate (a wall-clock limit in the studies) is asked every
// kStopCheckSteps steps; true ends the run at once with status stopped and the time reached,
// and a predicate that never says stop leaves the result bit-identical.
TEST(SingleWheelRig, StopPredicateEndsTheRunWhereItSaysStop) {
  const RigCase rig = table4_sand();
  int calls = 0;
  const DynamicRigResult stopped =
      run_single_wheel_rig(rig.wheel, rig.soil, {}, 0.2, 0.0, rig.vertical_load_N,
                           tm::SoilMemory{}, default_rule(), {}, [&calls] { return ++calls == 3; });
  EXPECT_EQ(stopped.status, RigStatus::stopped) << stopped.message;
  EXPECT_EQ(calls, 3);
  EXPECT_EQ(stopped.steps, 2 * kStopCheckSteps);  // asked at steps 0, 64 and 128
  EXPECT_DOUBLE_EQ(stopped.simulated_time_s, 2.0 * kStopCheckSteps * DynamicRigSettings{}.time_step_s);
  EXPECT_NE(stopped.message.find("stopped by the caller"), std::string::npos) << stopped.message;

  const DynamicRigResult plain = run(rig, 0.2);
  const DynamicRigResult asked = run_single_wheel_rig(rig.wheel, rig.soil, {}, 0.2, 0.0,
                                                      rig.vertical_load_N, tm::SoilMemory{},
                                                      default_rule(), {}, [] { return false; });
  ASSERT_EQ(plain.status, RigStatus::ok) << plain.message;
  ASSERT_EQ(asked.status, RigStatus::ok) << asked.message;
  EXPECT_EQ(bits(asked.mean.drawbar_pull_N), bits(plain.mean.drawbar_pull_N));
  EXPECT_EQ(bits(asked.mean_sinkage_m), bits(plain.mean_sinkage_m));
}

}  // namespace
}  // namespace roverlab::rig
