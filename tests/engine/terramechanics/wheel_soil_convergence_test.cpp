// Cross-check of the wheel–soil quadrature (docs/model.md §3): the engine's fixed-node
// Gauss–Legendre rule against an independent composite-Simpson reference written here straight
// from the docs/model.md §3 formulas (no engine internals), for the baseline model (no effects).
//
// The reference integrates over [theta_r, theta_f] with a uniform composite Simpson rule of
// kReferenceIntervals intervals; the reference is itself checked against twice the intervals.
// The node-count sweep prints and asserts the worst relative error per Gauss–Legendre node
// count, which justifies kDefaultNodesPerRegion (constants.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "engine/terramechanics/constants.hpp"
#include "engine/terramechanics/effects.hpp"
#include "engine/terramechanics/quadrature.hpp"
#include "engine/terramechanics/soil.hpp"
#include "engine/terramechanics/wheel.hpp"
#include "engine/terramechanics/wheel_soil.hpp"
#include "test_fixtures.hpp"

namespace roverlab::terramechanics {
namespace {

using test::clayey_soil_rho1600;
using test::cmu_like_soil;
using test::lunar_like_soil;
using test::table4_sand_rho1600;
using test::wheel_of;

// docs/model.md §3 target: the default rule agrees with a converged reference to 0.1 %.
constexpr double kDefaultRuleRelativeTolerance = 1e-3;
// Simpson intervals of the reference and of its own convergence check. The uniform composite
// Simpson rule converges only like h^(1+n) on the (theta_f - theta)^n endpoint behaviour of the
// stress (both ends of the arc: the rear region maps theta_r onto theta_f), so for the clay
// (n = 0.5) 2000 vs 4000 intervals still differ by ~6e-5 on a small DP; 8000 vs 16000 differ by
// < 1e-5 on every grid point, so 16000 is the reference (cost: ~0.5 s for the whole grid).
constexpr int kReferenceIntervals = 16000;
constexpr int kCheckIntervals = 8000;
// docs/model.md §3's suggested pair: reported for all soils, asserted to 1e-5 only for the n >= 1
// soils, where the endpoint behaviour is mild enough for it.
constexpr int kModelReferenceIntervals = 4000;
constexpr int kModelCoarseIntervals = 2000;
// Reference self-consistency: 1e-5 puts the reference error 100x below the 0.1 % target it is
// used to check, so a reported engine error is the engine's, not the reference's.
constexpr double kReferenceSelfConsistencyTolerance = 1e-5;
// Relative errors are taken against max(|value|, kForceFloorFraction * F_z) (torque: against
// max(|T|, kForceFloorFraction * F_z * r), the moment of that force at the rim, so the floor has
// the torque's unit). DP crosses zero as slip varies (and T does in skid, where the shear
// changes sign along the arc); a relative error of a value near zero is meaningless, so errors
// on values below 1 % of the vertical load (about the resolution of a drawbar-pull measurement)
// are measured against that floor instead. The floor does not relax F_z itself.
constexpr double kForceFloorFraction = 0.01;
// Node counts of the sweep: the candidates for the default (4..12), then larger ones for context.
constexpr int kSweepNodeCounts[] = {4, 6, 8, 10, 12, 16, 20, 24, 32};
// The lead's selection rule: the default should meet 0.1 % with this margin.
constexpr double kDesiredMargin = 5.0;

struct SoilCase {
  std::string name;
  SoilParameters soil;
  WheelGeometry wheel;
};

// The four soils of the grid (SI). Wheels: an ExoMars-sized rim for three, the CMU
// smooth-wheel width b = 0.05 m for the CMU fit (k_c < 0 needs k_c/b + k_phi > 0).
std::vector<SoilCase> soil_cases() {
  std::vector<SoilCase> cases;
  cases.push_back({"table4_sand", table4_sand_rho1600(), wheel_of(0.125, 0.12)});
  cases.push_back({"clayey", clayey_soil_rho1600(), wheel_of(0.125, 0.12)});
  cases.push_back({"cmu_like", cmu_like_soil(), wheel_of(0.1, 0.05)});
  cases.push_back({"lunar_like", lunar_like_soil(), wheel_of(0.125, 0.12)});
  return cases;
}

constexpr double kSinkageFractions[] = {0.01, 0.03, 0.1, 0.2, 0.35, 0.6};
constexpr double kSlips[] = {-1.0, -0.5, 0.0, 0.2, 0.5, 0.9};
constexpr double kReboundRatios[] = {0.0, 0.3};

struct Integrals {
  double normal_force_N = 0.0;
  double drawbar_pull_N = 0.0;
  double torque_Nm = 0.0;
};

// docs/model.md §3, written out independently of the engine, integrated by composite Simpson with
// `intervals` (even) uniform intervals on [theta_r, theta_f].
Integrals simpson_reference(const WheelGeometry& wheel, const SoilParameters& soil,
                            double sinkage_m, double slip, int intervals) {
  const double r = wheel.radius_m;
  const double b = wheel.width_m;
  const double theta_f = std::acos(1.0 - sinkage_m / r);
  const double theta_r =
      soil.rebound_ratio > 0.0 ? -std::acos(1.0 - soil.rebound_ratio * sinkage_m / r) : 0.0;
  const double theta_m = (soil.a0 + soil.a1 * slip) * theta_f;
  const double k = soil.k_c / b + soil.k_phi;
  const double cos_f = std::cos(theta_f);
  const double sin_f = std::sin(theta_f);

  auto sigma = [&](double theta) {
    double angle = theta;
    if (theta < theta_m) {
      angle = theta_f - (theta - theta_r) * (theta_f - theta_m) / (theta_m - theta_r);
    }
    const double cos_difference = std::max(std::cos(angle) - cos_f, 0.0);  // rounding at ends
    return k * std::pow(r, soil.n) * std::pow(cos_difference, soil.n);
  };
  auto tau = [&](double theta, double sigma_Pa) {
    const double j = r * ((theta_f - theta) - (1.0 - slip) * (sin_f - std::sin(theta)));
    const double mohr_coulomb = soil.cohesion_Pa + sigma_Pa * std::tan(soil.friction_angle_rad);
    const double strength = std::isinf(soil.adhesion_limit)
                                ? mohr_coulomb
                                : std::min(mohr_coulomb, soil.adhesion_limit * sigma_Pa);
    const double sign = j > 0.0 ? 1.0 : (j < 0.0 ? -1.0 : 0.0);
    return strength * (1.0 - std::exp(-std::abs(j) / soil.shear_modulus_m)) * sign;
  };

  const double h = (theta_f - theta_r) / intervals;
  Integrals sum{};
  for (int i = 0; i <= intervals; ++i) {
    const double theta = theta_r + h * i;
    const double weight = (i == 0 || i == intervals) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
    const double sigma_Pa = sigma(theta);
    const double tau_Pa = tau(theta, sigma_Pa);
    sum.normal_force_N += weight * (sigma_Pa * std::cos(theta) + tau_Pa * std::sin(theta));
    sum.drawbar_pull_N += weight * (tau_Pa * std::cos(theta) - sigma_Pa * std::sin(theta));
    sum.torque_Nm += weight * tau_Pa;
  }
  const double scale = h / 3.0;
  return {r * b * scale * sum.normal_force_N, r * b * scale * sum.drawbar_pull_N,
          r * r * b * scale * sum.torque_Nm};
}

struct Deviation {
  double worst = 0.0;
  std::string where;
};

// Largest of the three relative errors of `value` against `reference` (floors as above).
double relative_error(const Integrals& value, const Integrals& reference, double radius_m) {
  const double force_floor_N = kForceFloorFraction * std::abs(reference.normal_force_N);
  const double torque_floor_Nm = force_floor_N * radius_m;
  const double fz = std::abs(value.normal_force_N - reference.normal_force_N) /
                    std::max(std::abs(reference.normal_force_N), force_floor_N);
  const double dp = std::abs(value.drawbar_pull_N - reference.drawbar_pull_N) /
                    std::max(std::abs(reference.drawbar_pull_N), force_floor_N);
  const double torque = std::abs(value.torque_Nm - reference.torque_Nm) /
                        std::max(std::abs(reference.torque_Nm), torque_floor_Nm);
  return std::max({fz, dp, torque});
}

std::string case_label(const std::string& soil, double fraction, double slip, double rebound) {
  std::ostringstream label;
  label << soil << " z/r=" << fraction << " s=" << slip << " lambda=" << rebound;
  return label.str();
}

struct GridPoint {
  std::size_t soil_index;
  const SoilCase* soil_case;
  SoilParameters soil;  // with the rebound ratio of the point
  double sinkage_m;
  double slip;
  std::string label;
};

// The whole grid: 4 soils x 2 rebound ratios x 6 sinkages x 6 slips.
std::vector<GridPoint> grid(const std::vector<SoilCase>& cases) {
  std::vector<GridPoint> points;
  for (std::size_t index = 0; index < cases.size(); ++index) {
    const SoilCase& soil_case = cases[index];
    for (const double rebound : kReboundRatios) {
      SoilParameters soil = soil_case.soil;
      soil.rebound_ratio = rebound;
      for (const double fraction : kSinkageFractions) {
        for (const double slip : kSlips) {
          points.push_back({index, &soil_case, soil, fraction * soil_case.wheel.radius_m, slip,
                            case_label(soil_case.name, fraction, slip, rebound)});
        }
      }
    }
  }
  return points;
}

Integrals reference_at(const GridPoint& p, int intervals) {
  return simpson_reference(p.soil_case->wheel, p.soil, p.sinkage_m, p.slip, intervals);
}

Integrals engine_at(const GridPoint& p, const GaussLegendreRule& rule) {
  ContactState state{};
  state.sinkage_m = p.sinkage_m;
  state.slip = p.slip;
  const WheelSoilForces forces =
      evaluate_wheel_soil(p.soil_case->wheel, p.soil, EffectSet{}, state, SoilMemory{}, rule);
  return {forces.normal_force_N, forces.drawbar_pull_N, forces.resisting_torque_Nm};
}

std::string format_error(double error) {
  std::ostringstream text;
  text << std::scientific << std::setprecision(3) << error;
  return text.str();
}

TEST(WheelSoilConvergence, SimpsonReferenceIsConverged) {
  const std::vector<SoilCase> cases = soil_cases();
  Deviation worst_reference;
  Deviation worst_model_pair;
  for (const GridPoint& p : grid(cases)) {
    const double radius_m = p.soil_case->wheel.radius_m;
    const double error = relative_error(reference_at(p, kCheckIntervals),
                                        reference_at(p, kReferenceIntervals), radius_m);
    EXPECT_LE(error, kReferenceSelfConsistencyTolerance) << p.label;
    if (error > worst_reference.worst) worst_reference = {error, p.label};

    const double model_pair_error = relative_error(reference_at(p, kModelCoarseIntervals),
                                                   reference_at(p, kModelReferenceIntervals),
                                                   radius_m);
    if (p.soil.n >= 1.0) {
      EXPECT_LE(model_pair_error, kReferenceSelfConsistencyTolerance) << p.label << " (2000/4000)";
    }
    if (model_pair_error > worst_model_pair.worst) worst_model_pair = {model_pair_error, p.label};
  }
  std::cout << "[convergence] Simpson " << kCheckIntervals << " vs " << kReferenceIntervals
            << ": worst relative difference " << format_error(worst_reference.worst) << " at "
            << worst_reference.where << "\n";
  std::cout << "[convergence] Simpson " << kModelCoarseIntervals << " vs "
            << kModelReferenceIntervals << ": worst relative difference "
            << format_error(worst_model_pair.worst) << " at " << worst_model_pair.where << "\n";
  RecordProperty("simpson_self_consistency_worst", format_error(worst_reference.worst));
  RecordProperty("simpson_2000_4000_worst", format_error(worst_model_pair.worst));
}

TEST(WheelSoilConvergence, DefaultRuleMatchesSimpsonReference) {
  const std::vector<SoilCase> cases = soil_cases();
  const GaussLegendreRule rule(kDefaultNodesPerRegion);
  Deviation worst;
  for (const GridPoint& p : grid(cases)) {
    const Integrals reference = reference_at(p, kReferenceIntervals);
    const Integrals engine = engine_at(p, rule);
    const double error = relative_error(engine, reference, p.soil_case->wheel.radius_m);
    EXPECT_LE(error, kDefaultRuleRelativeTolerance)
        << p.label << std::setprecision(10) << "\n  engine F_z=" << engine.normal_force_N
        << " DP=" << engine.drawbar_pull_N << " T=" << engine.torque_Nm
        << "\n  ref    F_z=" << reference.normal_force_N << " DP=" << reference.drawbar_pull_N
        << " T=" << reference.torque_Nm;
    if (error > worst.worst) worst = {error, p.label};
  }
  std::cout << "[convergence] default " << kDefaultNodesPerRegion
            << " nodes/region: worst relative error " << format_error(worst.worst) << " at "
            << worst.where << "\n";
  RecordProperty("default_rule_worst_relative_error", format_error(worst.worst));
}

// The table that justifies kDefaultNodesPerRegion, asserted: the worst error falls with the
// node count until it reaches the reference's own accuracy (kReferenceSelfConsistencyTolerance,
// below which the sweep cannot tell errors apart), every count from the default up meets the
// 0.1 % target with the desired margin, and the smallest count that does is not above the
// default.
TEST(WheelSoilConvergence, NodeCountSweepConvergesAndJustifiesTheDefault) {
  const std::vector<SoilCase> cases = soil_cases();
  const std::vector<GridPoint> points = grid(cases);
  std::vector<Integrals> references;
  for (const GridPoint& p : points) references.push_back(reference_at(p, kReferenceIntervals));

  int smallest_with_margin = 0;
  double previous_worst = std::numeric_limits<double>::infinity();
  for (const int nodes : kSweepNodeCounts) {
    const GaussLegendreRule rule(nodes);
    Deviation worst;
    std::vector<double> worst_per_soil(cases.size(), 0.0);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const GridPoint& p = points[i];
      const double error =
          relative_error(engine_at(p, rule), references[i], p.soil_case->wheel.radius_m);
      worst_per_soil[p.soil_index] = std::max(worst_per_soil[p.soil_index], error);
      if (error > worst.worst) worst = {error, p.label};
    }
    std::cout << "[convergence] N=" << std::setw(2) << nodes << " nodes/region: worst "
              << format_error(worst.worst) << " (margin " << std::fixed << std::setprecision(2)
              << kDefaultRuleRelativeTolerance / worst.worst << "x to 0.1 %) at " << worst.where
              << "\n              per soil:";
    for (std::size_t s = 0; s < cases.size(); ++s) {
      std::cout << " " << cases[s].name << "=" << format_error(worst_per_soil[s]);
    }
    std::cout << "\n";
    RecordProperty("worst_relative_error_N" + std::to_string(nodes), format_error(worst.worst));
    if (smallest_with_margin == 0 && worst.worst * kDesiredMargin <= kDefaultRuleRelativeTolerance) {
      smallest_with_margin = nodes;
    }
    EXPECT_LE(worst.worst, std::max(previous_worst, kReferenceSelfConsistencyTolerance))
        << "N=" << nodes << ": the error grew with the node count above the reference's accuracy";
    if (nodes >= kDefaultNodesPerRegion) {
      EXPECT_LE(worst.worst * kDesiredMargin, kDefaultRuleRelativeTolerance)
          << "N=" << nodes << " misses 0.1 % with margin " << kDesiredMargin << " at "
          << worst.where;
    }
    previous_worst = worst.worst;
  }
  std::cout << "[convergence] smallest swept N meeting 0.1 % with margin " << kDesiredMargin
            << ": " << (smallest_with_margin > 0 ? std::to_string(smallest_with_margin) : "none")
            << " (default kDefaultNodesPerRegion = " << kDefaultNodesPerRegion << ")\n";
  EXPECT_GT(smallest_with_margin, 0);
  EXPECT_LE(smallest_with_margin, kDefaultNodesPerRegion);
}

}  // namespace
}  // namespace roverlab::terramechanics
