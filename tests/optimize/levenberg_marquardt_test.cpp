// Tests of optimize/levenberg_marquardt beyond the oracles both solvers meet (solvers_test.cpp):
// the exact active bound, Ipopt's validation messages word for word, non-finite residuals,
// what a failed or limited solve returns, concurrency and nesting without a lock, the stopping
// tests, and a cross-check of the two solvers (Levenberg–Marquardt against Ipopt) on the same
// problems.
#include "optimize/levenberg_marquardt.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <latch>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "optimize/least_squares.hpp"
#include "test_problems.hpp"

namespace roverlab::optimize {
namespace {

using test::active_bound_problem;
using test::DecayData;
using test::decay_problem;
using test::expect_bit_identical;
using test::exponential_root_problem;
using test::invalid_options;
using test::InvalidProblems;
using test::invalid_problems;
using test::message_of;
using test::rank_deficient_problem;
using test::kRecoveryRelativeTolerance;
using test::rosenbrock_problem;
using test::throwing_after;
using test::unevaluable_start_problem;

// Agreement of the two solvers' parameters (relative to max(|x|, 1)): each stops within ~1e-8
// (scaled gradient or step) of the same optimum; the Ipopt iterate on an active bound stays
// ~mu / multiplier ≲ 1e-9 inside it. The brief asks for 1e-6.
constexpr double kSolverAgreementTolerance = 1e-6;
// Agreement of the two solvers' standard errors (relative): both come from the same
// finite-difference J and formula at points that agree to ~1e-8; the difference is the change
// of J and of the cost between those points.
constexpr double kStandardErrorAgreementTolerance = 1e-5;
// Concurrency: threads per run (the brief asks for 4) and solves per thread, enough for the
// solves of different threads to overlap in time.
constexpr int kThreads = 4;
constexpr int kSolvesPerThread = 25;

// Gaussian peak on a linear baseline, 5 parameters and 200 weighted residuals with a fixed
// noise sequence: y = A exp(-(t - mu)² / (2 w²)) + c0 + c1 t on t in [0, 10).
struct PeakData {
  static constexpr std::size_t kPoints = 200;
  static constexpr double kSigma = 0.02;
  std::vector<double> t, y;
  PeakData() {
    for (std::size_t i = 0; i < kPoints; ++i) {
      const double ti = 0.05 * static_cast<double>(i);
      const double peak = 3.0 * std::exp(-(ti - 4.2) * (ti - 4.2) / (2.0 * 0.8 * 0.8));
      t.push_back(ti);
      y.push_back(peak + 0.5 + 0.1 * ti + kSigma * std::sin(2.3 * static_cast<double>(i)));
    }
  }
};

BoundedLeastSquaresProblem peak_problem(const PeakData& data) {
  BoundedLeastSquaresProblem problem;
  problem.parameter_names = {"amplitude", "centre", "width", "offset", "slope"};
  problem.initial = {1.0, 5.0, 1.5, 0.0, 0.0};
  problem.lower = {0.0, 0.0, 0.05, -5.0, -1.0};
  problem.upper = {10.0, 10.0, 5.0, 5.0, 1.0};
  problem.residual_count = data.t.size();
  problem.residuals = [&data](std::span<const double> x, std::span<double> r) {
    for (std::size_t k = 0; k < data.t.size(); ++k) {
      const double u = (data.t[k] - x[1]) / x[2];
      const double model = x[0] * std::exp(-0.5 * u * u) + x[3] + x[4] * data.t[k];
      r[k] = (model - data.y[k]) / PeakData::kSigma;
    }
    return true;
  };
  return problem;
}

// The two solvers' results on one problem: both converged, parameters within
// kSolverAgreementTolerance · max(|x|, 1), and costs close.
void expect_solvers_agree(const BoundedLeastSquaresProblem& problem) {
  const LeastSquaresResult ipopt = solve_bounded_least_squares(problem);
  const LeastSquaresResult lm = solve_bounded_levenberg_marquardt(problem);
  ASSERT_EQ(ipopt.status, LeastSquaresStatus::converged) << ipopt.message;
  ASSERT_EQ(lm.status, LeastSquaresStatus::converged) << lm.message;
  for (std::size_t i = 0; i < problem.initial.size(); ++i) {
    EXPECT_NEAR(lm.x[i], ipopt.x[i],
                kSolverAgreementTolerance * std::max(std::abs(ipopt.x[i]), 1.0))
        << problem.parameter_names[i];
  }
  EXPECT_NEAR(lm.cost, ipopt.cost, kSolverAgreementTolerance * std::max(ipopt.cost, 1.0));
}

TEST(LevenbergMarquardt, ActiveBoundIsMetExactly) {
  bool outside_box = false;
  const LeastSquaresResult result =
      solve_bounded_levenberg_marquardt(active_bound_problem(&outside_box));
  ASSERT_EQ(result.status, LeastSquaresStatus::converged) << result.message;
  // The projection puts the parameter exactly on its bound, and the active set keeps it there.
  EXPECT_EQ(result.x[0], 2.0);
  // With x1 = 2 fixed, the optimum of (x2 + 2)² + ¼ (2 x2 + 6)² is x2 = -2.5.
  EXPECT_NEAR(result.x[1], -2.5, kRecoveryRelativeTolerance * 2.5);
  EXPECT_FALSE(outside_box) << "the model was evaluated outside [lower, upper]";
}

TEST(LevenbergMarquardt, InvalidInputThrowsTheIpoptSolversMessages) {
  // Same validation, same words as the Ipopt solver.
  const DecayData data;
  const auto lm = solve_bounded_levenberg_marquardt;
  const auto ipopt = solve_bounded_least_squares;
  InvalidProblems invalid = invalid_problems(data);
  BoundedLeastSquaresProblem no_function = decay_problem(data);
  no_function.residuals = nullptr;
  for (const BoundedLeastSquaresProblem* problem :
       {&invalid.crossed, &invalid.outside, &invalid.two_errors, &invalid.not_a_number,
        &no_function}) {
    EXPECT_EQ(message_of(lm, *problem), message_of(ipopt, *problem));
    EXPECT_NE(message_of(lm, *problem), "no exception");
  }
  EXPECT_EQ(message_of(lm, decay_problem(data), invalid_options()),
            message_of(ipopt, decay_problem(data), invalid_options()));
}

TEST(LevenbergMarquardt, NonFiniteResidualsCountAsInvalid) {
  // The same problem, but the model "returns true" with NaN beyond x = 2.
  BoundedLeastSquaresProblem problem = exponential_root_problem(0.0);
  problem.residuals = [](std::span<const double> x, std::span<double> r) {
    r[0] = x[0] > 2.0 ? std::numeric_limits<double>::quiet_NaN() : std::exp(x[0]) - std::exp(1.5);
    return true;
  };
  const LeastSquaresResult result = solve_bounded_levenberg_marquardt(problem);
  ASSERT_EQ(result.status, LeastSquaresStatus::converged) << result.message;
  EXPECT_NEAR(result.x[0], 1.5, kRecoveryRelativeTolerance * 1.5);
}

TEST(LevenbergMarquardt, UnevaluableInitialPointReturnsTheStart) {
  const BoundedLeastSquaresProblem problem = unevaluable_start_problem();
  const LeastSquaresResult result = solve_bounded_levenberg_marquardt(problem);
  EXPECT_EQ(result.status, LeastSquaresStatus::infeasible_or_failed);
  EXPECT_EQ(result.x, problem.initial);
}

TEST(LevenbergMarquardt, CallbackErrorKeepsTheResultShape) {
  // A throw after some successful evaluations: parameters and standard errors keep their
  // sizes, the standard errors undefined.
  const DecayData data;
  const BoundedLeastSquaresProblem problem =
      throwing_after(decay_problem(data), 12, "soil model diverged");
  const LeastSquaresResult late = solve_bounded_levenberg_marquardt(problem);
  EXPECT_EQ(late.status, LeastSquaresStatus::callback_error);
  ASSERT_EQ(late.standard_errors.size(), 3u);
  EXPECT_TRUE(std::isnan(late.standard_errors[0]));
  EXPECT_EQ(late.x.size(), 3u);
}

TEST(LevenbergMarquardt, ConcurrentSolvesOfDifferentProblemsMatchSerialSolves) {
  // Four different problems, each solved serially, then all at once on four threads (released
  // together by a latch, each repeating its solve): no lock, and every result is the serial
  // one bit for bit.
  const DecayData decay;
  const PeakData peak;
  bool outside_box = false;  // written only by the active-bound thread
  const std::vector<BoundedLeastSquaresProblem> problems = {
      decay_problem(decay), peak_problem(peak), rosenbrock_problem(),
      active_bound_problem(&outside_box)};
  ASSERT_EQ(problems.size(), static_cast<std::size_t>(kThreads));

  std::vector<LeastSquaresResult> serial;
  for (const auto& problem : problems) {
    serial.push_back(solve_bounded_levenberg_marquardt(problem));
    ASSERT_EQ(serial.back().status, LeastSquaresStatus::converged) << serial.back().message;
  }

  std::vector<std::vector<LeastSquaresResult>> parallel(kThreads);
  std::latch start(kThreads);
  std::vector<std::thread> threads;
  for (int k = 0; k < kThreads; ++k) {
    threads.emplace_back([&, k] {
      start.arrive_and_wait();
      for (int repeat = 0; repeat < kSolvesPerThread; ++repeat) {
        parallel[k].push_back(solve_bounded_levenberg_marquardt(problems[k]));
      }
    });
  }
  for (auto& thread : threads) {
    thread.join();
  }
  for (int k = 0; k < kThreads; ++k) {
    for (const LeastSquaresResult& result : parallel[k]) {
      expect_bit_identical(result, serial[k]);
    }
  }
  EXPECT_FALSE(outside_box);
}

TEST(LevenbergMarquardt, NestedSolveWorks) {
  // No lock: a residual function may run a solve of its own (here on every call).
  BoundedLeastSquaresProblem problem = rosenbrock_problem();
  const auto rosenbrock = problem.residuals;
  int inner_converged = 0;
  int calls = 0;
  problem.residuals = [&](std::span<const double> x, std::span<double> r) {
    ++calls;
    inner_converged += solve_bounded_levenberg_marquardt(rosenbrock_problem()).status ==
                       LeastSquaresStatus::converged;
    return rosenbrock(x, r);
  };
  const LeastSquaresResult outer = solve_bounded_levenberg_marquardt(problem);
  EXPECT_EQ(outer.status, LeastSquaresStatus::converged) << outer.message;
  EXPECT_EQ(inner_converged, calls);
}

TEST(LevenbergMarquardt, IterationLimitKeepsAnEvaluatedPoint) {
  LeastSquaresOptions options;
  options.max_iterations = 2;
  const LeastSquaresResult result =
      solve_bounded_levenberg_marquardt(rosenbrock_problem(), options);
  EXPECT_EQ(result.status, LeastSquaresStatus::max_iterations) << result.message;
  EXPECT_TRUE(std::isfinite(result.cost));

  // No iteration at all: the start, evaluated.
  options.max_iterations = 0;
  const LeastSquaresResult none = solve_bounded_levenberg_marquardt(rosenbrock_problem(), options);
  EXPECT_EQ(none.status, LeastSquaresStatus::max_iterations) << none.message;
  EXPECT_EQ(none.iterations, 0);
  EXPECT_EQ(none.x, rosenbrock_problem().initial);
}

TEST(LevenbergMarquardt, RankDeficientFitConvergesOnTheIdentifiableSum) {
  // Only the sum x1 + x2 is identifiable: JᵀJ is singular (the damping keeps the steps
  // defined, and the gradient has no component along the null direction).
  const LeastSquaresResult result = solve_bounded_levenberg_marquardt(rank_deficient_problem());
  EXPECT_EQ(result.status, LeastSquaresStatus::converged) << result.message;
  // Least squares in s = x1 + x2: (1·1 + 2·1.9) / (1 + 4) = 0.96.
  EXPECT_NEAR(result.x[0] + result.x[1], 0.96, kRecoveryRelativeTolerance);
}

TEST(LevenbergMarquardt, EachStoppingTestEndsWithinItsTolerance) {
  // A noisy decay fit (non-zero residuals, linear Gauss–Newton convergence) solved with loose
  // tolerances, chosen so that each of the three tests (projected gradient, step size,
  // relative cost change at τ²) ends one of the solves. Each stop is within τ (relative to
  // max(|x|, 1)) of the tightly converged answer: the step test bounds the last step by τ, and
  // the other two stop later than the point where the step falls below τ here.
  const DecayData data(1.0);
  const BoundedLeastSquaresProblem problem = decay_problem(data);
  const LeastSquaresResult tight = solve_bounded_levenberg_marquardt(problem);
  ASSERT_EQ(tight.status, LeastSquaresStatus::converged) << tight.message;
  std::vector<std::string> criteria;
  for (const double tolerance : {1e-1, 1e-2, 3e-3}) {
    LeastSquaresOptions options;
    options.tolerance = tolerance;
    const LeastSquaresResult loose = solve_bounded_levenberg_marquardt(problem, options);
    ASSERT_EQ(loose.status, LeastSquaresStatus::converged) << loose.message;
    EXPECT_GT(loose.iterations, 0) << "stopped at the start for tolerance " << tolerance;
    for (std::size_t i = 0; i < problem.initial.size(); ++i) {
      EXPECT_NEAR(loose.x[i], tight.x[i], tolerance * std::max(std::abs(tight.x[i]), 1.0))
          << problem.parameter_names[i] << ", tolerance " << tolerance;
    }
    criteria.push_back(loose.message);
  }
  const auto stopped_on = [&](const char* criterion) {
    return std::any_of(criteria.begin(), criteria.end(), [&](const std::string& message) {
      return message.find(criterion) != std::string::npos;
    });
  };
  EXPECT_TRUE(stopped_on("projected gradient below tolerance"));
  EXPECT_TRUE(stopped_on("step size below tolerance"));
  EXPECT_TRUE(stopped_on("relative cost change below tolerance"));
}

// --- cross-check against the Ipopt solver ----------------------------------------------------

TEST(LevenbergMarquardtVersusIpopt, AgreeOnExponentialFit) {
  const DecayData data;
  expect_solvers_agree(decay_problem(data));
}

TEST(LevenbergMarquardtVersusIpopt, AgreeOnBoundedNonzeroResidualFit) {
  // Noisy decay data with the rate capped below its unconstrained optimum (≈ 1.3): the bound
  // b ≤ 1 is active and the optimum has non-zero residuals.
  const DecayData data(0.01);
  BoundedLeastSquaresProblem problem = decay_problem(data);
  problem.upper[1] = 1.0;
  expect_solvers_agree(problem);
  EXPECT_EQ(solve_bounded_levenberg_marquardt(problem).x[1], 1.0);
}

TEST(LevenbergMarquardtVersusIpopt, AgreeOnFiveParameterPeakFit) {
  // Interior optimum with non-zero residuals: the standard errors agree too.
  const PeakData data;
  const BoundedLeastSquaresProblem problem = peak_problem(data);
  expect_solvers_agree(problem);
  const LeastSquaresResult ipopt = solve_bounded_least_squares(problem);
  const LeastSquaresResult lm = solve_bounded_levenberg_marquardt(problem);
  for (std::size_t i = 0; i < problem.initial.size(); ++i) {
    EXPECT_NEAR(lm.standard_errors[i], ipopt.standard_errors[i],
                kStandardErrorAgreementTolerance * ipopt.standard_errors[i])
        << problem.parameter_names[i];
  }
}

}  // namespace
}  // namespace roverlab::optimize
