// Quasi-static single wheel (docs/model.md §3): the bracketing solve of F_z(z) = W — force balance
// at the solution, monotone sinkage in load, the no-equilibrium case, its cost, tiny loads, and
// a bounded search on a degenerate radius.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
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

using test::clayey_soil;
using test::default_rule;
using test::kDegToRad;
using test::lunar_like_soil;
using test::table4_sand;
using test::wheel_of;

// Cost bound: ~10 bracket doublings plus ~10-20 Brent steps on a smooth monotone curve.
constexpr int kMaxEvaluations = 60;
// "Tiny" sinkage for a 1 mN load on a rover wheel: far below 0.1 mm, far above 0.
constexpr double kTinyLoad_N = 1e-3;
constexpr double kTinySinkageBound_m = 1e-4;

// A very soft soil (fresh snow-like pressure–sinkage): it cannot carry a heavy load.
SoilParameters soft_soil() {
  SoilParameters soil = lunar_like_soil();
  soil.n = 1.6;
  soil.k_c = 4.4e3;
  soil.k_phi = 196.7e3;
  soil.cohesion_Pa = 1.0e3;
  soil.friction_angle_rad = 19.7 * kDegToRad;
  return soil;
}

QuasiStaticResult solve(const WheelGeometry& wheel, const SoilParameters& soil, double load_N,
                        double slip = 0.2, const EffectSet& effects = EffectSet{},
                        double slip_angle_rad = 0.0) {
  return solve_quasi_static(wheel, soil, effects, slip, slip_angle_rad, load_N, SoilMemory{},
                            default_rule());
}

EffectSet all_effects() {
  EffectSet e{};
  e.grousers.enabled = true;
  e.slip_sinkage.enabled = true;
  e.bulldozing.enabled = true;
  e.lateral.enabled = true;
  e.rolling_resistance.enabled = true;
  e.rolling_resistance.coefficient = 0.05;
  return e;
}

struct SolveCase {
  std::string name;
  SoilParameters soil;
  WheelGeometry wheel;
  EffectSet effects;
  double slip_angle_rad;
};

std::vector<SolveCase> solve_cases() {
  WheelGeometry grousered = wheel_of(0.1, 0.1);
  grousered.grousers.count = 18;
  grousered.grousers.height_m = 0.01;
  return {
      {"sand", table4_sand(), wheel_of(0.1, 0.1), EffectSet{}, 0.0},
      {"clay", clayey_soil(), wheel_of(0.125, 0.12), EffectSet{}, 0.0},
      {"lunar", lunar_like_soil(), wheel_of(0.125, 0.12), EffectSet{}, 0.0},
      {"sand all effects beta 10 deg", table4_sand(), grousered, all_effects(), 10.0 * kDegToRad},
  };
}

constexpr double kLoads_N[] = {5.0, 20.0, 60.0, 150.0, 300.0};
constexpr double kSlips[] = {-0.7, -0.2, 0.0, 0.3, 0.8};

TEST(QuasiStatic, VerticalForceBalancesLoad) {
  for (const SolveCase& c : solve_cases()) {
    for (const double load_N : kLoads_N) {
      for (const double slip : kSlips) {
        const QuasiStaticResult q = solve(c.wheel, c.soil, load_N, slip, c.effects, c.slip_angle_rad);
        const std::string what =
            c.name + " W=" + std::to_string(load_N) + " s=" + std::to_string(slip);
        ASSERT_EQ(q.status, QuasiStaticStatus::ok) << what;
        EXPECT_GT(q.sinkage_m, 0.0) << what;
        EXPECT_LT(q.sinkage_m, c.wheel.radius_m) << what;
        EXPECT_LE(std::abs(q.forces.normal_force_N - load_N), kQuasiStaticLoadTolerance * load_N)
            << what << " F_z=" << q.forces.normal_force_N;
        // The returned forces are the law at the returned sinkage.
        ContactState state{};
        state.sinkage_m = q.sinkage_m;
        state.slip = slip;
        state.slip_angle_rad = c.slip_angle_rad;
        const WheelSoilForces at_solution = evaluate_wheel_soil(c.wheel, c.soil, c.effects, state,
                                                                SoilMemory{}, default_rule());
        EXPECT_EQ(q.forces.normal_force_N, at_solution.normal_force_N) << what;
        EXPECT_EQ(q.forces.drawbar_pull_N, at_solution.drawbar_pull_N) << what;
      }
    }
  }
}

TEST(QuasiStatic, SinkageGrowsWithLoad) {
  for (const SolveCase& c : solve_cases()) {
    for (const double slip : kSlips) {
      double previous_m = 0.0;
      for (const double load_N : kLoads_N) {
        const QuasiStaticResult q = solve(c.wheel, c.soil, load_N, slip, c.effects, c.slip_angle_rad);
        ASSERT_EQ(q.status, QuasiStaticStatus::ok);
        EXPECT_GT(q.sinkage_m, previous_m) << c.name << " W=" << load_N << " s=" << slip;
        previous_m = q.sinkage_m;
      }
    }
  }
}

TEST(QuasiStatic, ImpossibleLoadHasNoEquilibrium) {
  const WheelGeometry wheel = wheel_of(0.1, 0.05);
  const double huge_load_N = 1e6;
  for (const double slip : {-0.5, 0.0, 0.5}) {
    const QuasiStaticResult q = solve(wheel, soft_soil(), huge_load_N, slip);
    EXPECT_EQ(q.status, QuasiStaticStatus::no_equilibrium) << "s=" << slip;
    EXPECT_LT(q.forces.normal_force_N, huge_load_N);
    EXPECT_LT(q.evaluations, kMaxEvaluations);
  }
}

TEST(QuasiStatic, FewEvaluations) {
  int worst = 0;
  for (const SolveCase& c : solve_cases()) {
    for (const double load_N : kLoads_N) {
      for (const double slip : kSlips) {
        const QuasiStaticResult q = solve(c.wheel, c.soil, load_N, slip, c.effects, c.slip_angle_rad);
        EXPECT_LT(q.evaluations, kMaxEvaluations) << c.name << " W=" << load_N << " s=" << slip;
        worst = std::max(worst, q.evaluations);
      }
    }
  }
  RecordProperty("worst_evaluations", worst);
}

TEST(QuasiStatic, TinyLoadGivesTinyPositiveSinkage) {
  for (const SolveCase& c : solve_cases()) {
    const QuasiStaticResult q = solve(c.wheel, c.soil, kTinyLoad_N, 0.2, c.effects, c.slip_angle_rad);
    ASSERT_EQ(q.status, QuasiStaticStatus::ok) << c.name;
    EXPECT_GT(q.sinkage_m, 0.0) << c.name;
    EXPECT_LT(q.sinkage_m, kTinySinkageBound_m) << c.name;
    EXPECT_GT(q.forces.normal_force_N, 0.0) << c.name;
  }
}

// A radius whose r/1024 underflows to 0 (the smallest denormal): the outward bracket cannot
// grow; the search ends after its step cap as not converged instead of spinning for ever.
TEST(QuasiStatic, DenormalRadiusEndsAsNotConverged) {
  const WheelGeometry wheel = wheel_of(5e-324, 0.05);
  const QuasiStaticResult q = solve(wheel, table4_sand(), 50.0, 0.2);
  EXPECT_EQ(q.status, QuasiStaticStatus::not_converged);
  EXPECT_LE(q.evaluations, kQuasiStaticMaxBracketSteps + 2);  // the steps + the final one
}

}  // namespace
}  // namespace roverlab::terramechanics
