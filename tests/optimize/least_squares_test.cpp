// Tests of optimize/least_squares that only the Ipopt solver promises: concurrent solves are
// serialised inside and match the serial one, a nested solve is refused. The oracles both
// solvers meet are in solvers_test.cpp.
#include "optimize/least_squares.hpp"

#include <gtest/gtest.h>

#include <span>
#include <thread>
#include <vector>

#include "test_problems.hpp"

namespace roverlab::optimize {
namespace {

using test::bit_identical;
using test::DecayData;
using test::decay_problem;
using test::rosenbrock_problem;

TEST(LeastSquares, ConcurrentSolvesMatchSerialSolve) {
  // Solves from several threads are serialised inside (MUMPS is not thread-safe) and give the
  // serial answer bit for bit.
  const DecayData data;
  const LeastSquaresResult serial = solve_bounded_least_squares(decay_problem(data));
  std::vector<LeastSquaresResult> results(4);
  std::vector<std::thread> threads;
  for (auto& slot : results) {
    threads.emplace_back(
        [&data, &slot] { slot = solve_bounded_least_squares(decay_problem(data)); });
  }
  for (auto& thread : threads) {
    thread.join();
  }
  for (const auto& parallel : results) {
    EXPECT_TRUE(bit_identical(parallel.x, serial.x));
    EXPECT_EQ(parallel.residual_evaluations, serial.residual_evaluations);
  }
}

TEST(LeastSquares, NestedSolveIsRefused) {
  BoundedLeastSquaresProblem problem = rosenbrock_problem();
  const auto rosenbrock = problem.residuals;
  LeastSquaresStatus inner_status = LeastSquaresStatus::converged;
  problem.residuals = [&](std::span<const double> x, std::span<double> r) {
    inner_status = solve_bounded_least_squares(rosenbrock_problem()).status;
    return rosenbrock(x, r);
  };
  LeastSquaresOptions options;
  options.max_iterations = 1;
  solve_bounded_least_squares(problem, options);
  EXPECT_EQ(inner_status, LeastSquaresStatus::infeasible_or_failed);
}

}  // namespace
}  // namespace roverlab::optimize
