// The oracles both bounded least-squares solvers must meet, one parameterised test over the
// two (Ipopt, optimize/least_squares, and Levenberg–Marquardt, optimize/levenberg_marquardt):
// closed-form fits, Rosenbrock, an active bound, invalid input and regions, callback errors,
// determinism, silence and standard errors against ordinary linear regression. What only one
// solver promises stays in least_squares_test.cpp or levenberg_marquardt_test.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "optimize/least_squares.hpp"
#include "optimize/levenberg_marquardt.hpp"
#include "test_problems.hpp"

namespace roverlab::optimize {
namespace {

using test::active_bound_problem;
using test::DecayData;
using test::decay_problem;
using test::expect_bit_identical;
using test::invalid_options;
using test::InvalidProblems;
using test::invalid_problems;
using test::invalid_region_problem;
using test::LinearFitData;
using test::message_of;
using test::output_of_typical_solves;
using test::rank_deficient_problem;
using test::kRecoveryRelativeTolerance;
using test::rosenbrock_problem;
using test::throwing_after;
using test::unevaluable_start_problem;

// Distance of the Rosenbrock solution from (1, 1): a zero-residual minimum, as above.
constexpr double kRosenbrockTolerance = 1e-6;
// Distance of a bound-constrained solution from its active bound: the Ipopt interior-point
// iterate stays ~mu / multiplier inside the box, with final mu ~ tol / 10 (Levenberg–Marquardt
// projects onto the bound exactly).
constexpr double kActiveBoundTolerance = 1e-6;
// Standard errors against the analytic formula: the central-difference Jacobian of a linear
// model is exact up to rounding (~1e-16 / 1e-6 relative step ≈ 1e-10), and the fitted point
// enters the residual sum of squares only to second order.
constexpr double kStandardErrorRelativeTolerance = 1e-6;

using SolveFunction = LeastSquaresResult (*)(const BoundedLeastSquaresProblem&,
                                             const LeastSquaresOptions&);

struct Solver {
  const char* name;
  SolveFunction solve;
};

const Solver kSolvers[] = {{"Ipopt", &solve_bounded_least_squares},
                           {"LevenbergMarquardt", &solve_bounded_levenberg_marquardt}};

class BoundedLeastSquares : public ::testing::TestWithParam<Solver> {
 protected:
  static LeastSquaresResult solve(const BoundedLeastSquaresProblem& problem,
                                  const LeastSquaresOptions& options = {}) {
    return GetParam().solve(problem, options);
  }
};

TEST_P(BoundedLeastSquares, ExponentialDecayFitRecoversParameters) {
  const DecayData data;
  const LeastSquaresResult result = solve(decay_problem(data));
  ASSERT_EQ(result.status, LeastSquaresStatus::converged) << result.message;
  EXPECT_NEAR(result.x[0], DecayData::kA, kRecoveryRelativeTolerance * DecayData::kA);
  EXPECT_NEAR(result.x[1], DecayData::kB, kRecoveryRelativeTolerance * DecayData::kB);
  EXPECT_NEAR(result.x[2], DecayData::kC, kRecoveryRelativeTolerance * DecayData::kC);
  EXPECT_LT(result.cost, 1e-12);
  ASSERT_EQ(result.residuals.size(), data.t.size());
  EXPECT_GT(result.iterations, 0);
  EXPECT_GT(result.residual_evaluations, result.iterations);
}

TEST_P(BoundedLeastSquares, RosenbrockReachesMinimumFromClassicStart) {
  const LeastSquaresResult result = solve(rosenbrock_problem());
  ASSERT_EQ(result.status, LeastSquaresStatus::converged) << result.message;
  EXPECT_NEAR(result.x[0], 1.0, kRosenbrockTolerance);
  EXPECT_NEAR(result.x[1], 1.0, kRosenbrockTolerance);
  EXPECT_LT(result.cost, 1e-12);
}

TEST_P(BoundedLeastSquares, OptimumOutsideBoxEndsOnActiveBound) {
  // Unconstrained optimum (3, -2); the box caps x1 at 2.
  bool outside_box = false;
  const LeastSquaresResult result = solve(active_bound_problem(&outside_box));
  ASSERT_EQ(result.status, LeastSquaresStatus::converged) << result.message;
  EXPECT_NEAR(result.x[0], 2.0, kActiveBoundTolerance);
  EXPECT_LE(result.x[0], 2.0);
  EXPECT_FALSE(outside_box) << "the model was evaluated outside [lower, upper]";
}

TEST_P(BoundedLeastSquares, InvalidInputThrowsNamingTheParameter) {
  const DecayData data;
  const InvalidProblems invalid = invalid_problems(data);
  const SolveFunction solve_function = GetParam().solve;

  EXPECT_NE(message_of(solve_function, invalid.crossed).find("'k_phi'"), std::string::npos)
      << message_of(solve_function, invalid.crossed);
  EXPECT_NE(message_of(solve_function, invalid.outside).find("'n'"), std::string::npos)
      << message_of(solve_function, invalid.outside);
  EXPECT_NE(message_of(solve_function, invalid.not_a_number).find("'k_c'"), std::string::npos);

  // Every error is listed, not only the first.
  const std::string both = message_of(solve_function, invalid.two_errors);
  EXPECT_NE(both.find("'k_phi'"), std::string::npos) << both;
  EXPECT_NE(both.find("'n'"), std::string::npos) << both;

  // Tolerance 0 and a negative typical value for b.
  const std::string options_message =
      message_of(solve_function, decay_problem(data), invalid_options());
  EXPECT_NE(options_message.find("tolerance"), std::string::npos) << options_message;
  EXPECT_NE(options_message.find("'b'"), std::string::npos) << options_message;
}

TEST_P(BoundedLeastSquares, InvalidRegionIsAvoided) {
  // r = e^x - e^1.5, invalid for x > 2. From x = 0 the Gauss–Newton step lands at x ≈ 3.5,
  // inside the invalid region, so the solver must backtrack or damp the step to reach x = 1.5.
  int invalid_calls = 0;
  const LeastSquaresResult result = solve(invalid_region_problem(&invalid_calls));
  ASSERT_EQ(result.status, LeastSquaresStatus::converged) << result.message;
  EXPECT_NEAR(result.x[0], 1.5, kRecoveryRelativeTolerance * 1.5);
  EXPECT_GT(invalid_calls, 0) << "the test no longer reaches the invalid region";
  ASSERT_EQ(result.standard_errors.size(), 1u);
  EXPECT_TRUE(std::isnan(result.standard_errors[0])) << "m = p: no standard error";
}

TEST_P(BoundedLeastSquares, UnevaluableInitialPointIsAFailureNotACrash) {
  const LeastSquaresResult result = solve(unevaluable_start_problem());
  EXPECT_EQ(result.status, LeastSquaresStatus::infeasible_or_failed);
  EXPECT_NE(result.message.find("initial point"), std::string::npos) << result.message;
  EXPECT_TRUE(result.residuals.empty());
  EXPECT_TRUE(std::isnan(result.cost));
}

TEST_P(BoundedLeastSquares, ThrowingResidualStopsWithCallbackError) {
  const DecayData data;
  // Throws after some successful evaluations (inside a finite difference or a trial step).
  BoundedLeastSquaresProblem problem =
      throwing_after(decay_problem(data), 12, "soil model diverged");
  const LeastSquaresResult late = solve(problem);
  EXPECT_EQ(late.status, LeastSquaresStatus::callback_error);
  EXPECT_NE(late.message.find("soil model diverged"), std::string::npos) << late.message;
  EXPECT_EQ(late.residual_evaluations, 13) << "no call after the throw";
  EXPECT_TRUE(late.residuals.empty());
  EXPECT_TRUE(std::isnan(late.cost));
  EXPECT_EQ(to_string(late.status), "callback_error");

  // Throws at the very first call, with a type not derived from std::exception.
  problem.residuals = [](std::span<const double>, std::span<double>) -> bool { throw 42; };
  const LeastSquaresResult first = solve(problem);
  EXPECT_EQ(first.status, LeastSquaresStatus::callback_error);
  EXPECT_FALSE(first.message.empty());
  EXPECT_EQ(first.residual_evaluations, 1);
}

TEST_P(BoundedLeastSquares, SameInputGivesBitIdenticalResult) {
  const DecayData data;
  const LeastSquaresResult first = solve(decay_problem(data));
  const LeastSquaresResult second = solve(decay_problem(data));
  expect_bit_identical(first, second);
}

TEST_P(BoundedLeastSquares, IterationLimitIsReported) {
  LeastSquaresOptions options;
  options.max_iterations = 2;
  const LeastSquaresResult result = solve(rosenbrock_problem(), options);
  EXPECT_EQ(result.status, LeastSquaresStatus::max_iterations) << result.message;
  EXPECT_EQ(result.iterations, 2);
  EXPECT_EQ(result.residuals.size(), 2u);
}

TEST_P(BoundedLeastSquares, SolvePrintsNothing) {
  // Successful, iteration-limited, unevaluable-start and throwing solves: nothing on stdout or
  // stderr (for Ipopt: its banner, iteration log and warnings stay silent).
  const auto [out, err] = output_of_typical_solves(GetParam().solve);
  EXPECT_EQ(out, "");
  EXPECT_EQ(err, "");
}

TEST_P(BoundedLeastSquares, LinearFitStandardErrorsMatchAnalyticFormula) {
  // y = alpha + beta t + e with a fixed, known noise sequence of standard deviation sigma;
  // residuals weighted by 1/sigma, against the closed-form OLS fit and standard errors.
  const LinearFitData data;
  const LeastSquaresResult result = solve(data.problem());
  ASSERT_EQ(result.status, LeastSquaresStatus::converged) << result.message;
  EXPECT_NEAR(result.x[0], data.alpha_hat,
              kRecoveryRelativeTolerance * std::abs(data.alpha_hat));
  EXPECT_NEAR(result.x[1], data.beta_hat, kRecoveryRelativeTolerance * std::abs(data.beta_hat));
  EXPECT_NEAR(result.cost, 0.5 * data.rss / (LinearFitData::kSigma * LinearFitData::kSigma),
              kStandardErrorRelativeTolerance * result.cost);
  ASSERT_EQ(result.standard_errors.size(), 2u);
  EXPECT_NEAR(result.standard_errors[0], data.se_alpha,
              kStandardErrorRelativeTolerance * data.se_alpha);
  EXPECT_NEAR(result.standard_errors[1], data.se_beta,
              kStandardErrorRelativeTolerance * data.se_beta);
}

TEST_P(BoundedLeastSquares, StandardErrorsUndefinedForRankDeficientJacobian) {
  // Only the sum x1 + x2 is identifiable: JᵀJ is singular.
  const LeastSquaresResult result = solve(rank_deficient_problem());
  ASSERT_EQ(result.standard_errors.size(), 2u);
  EXPECT_TRUE(std::isnan(result.standard_errors[0]));
  EXPECT_TRUE(std::isnan(result.standard_errors[1]));
}

INSTANTIATE_TEST_SUITE_P(Solvers, BoundedLeastSquares, ::testing::ValuesIn(kSolvers),
                         [](const ::testing::TestParamInfo<Solver>& info) {
                           return std::string(info.param.name);
                         });

}  // namespace
}  // namespace roverlab::optimize
