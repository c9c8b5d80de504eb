// Shared test problems and fixtures of the optimize tests (least_squares_test.cpp for the Ipopt
// solver, levenberg_marquardt_test.cpp for the Levenberg–Marquardt solver): both solvers are
// checked against the same oracles, built here once so that they see the same doubles.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "optimize/least_squares.hpp"

namespace roverlab::optimize::test {

/// Relative accuracy of parameters recovered from noise-free data [-]: both solvers stop on a
/// tolerance of 1e-8 (Ipopt: the scaled gradient; Levenberg–Marquardt: the projected gradient
/// or a relative step) at a zero-residual optimum, where Gauss–Newton converges quadratically,
/// so the error is orders of magnitude below this.
inline constexpr double kRecoveryRelativeTolerance = 1e-6;

// Exponential decay y = a exp(-b t) + c sampled on t in [0, 6].
struct DecayData {
  static constexpr double kA = 2.5;
  static constexpr double kB = 1.3;
  static constexpr double kC = 0.4;
  std::vector<double> t, y;
  explicit DecayData(double noise = 0.0) {
    for (int i = 0; i < 40; ++i) {
      const double ti = 0.15 * i;
      t.push_back(ti);
      // Fixed, deterministic "noise" of amplitude `noise` (zero by default).
      y.push_back(kA * std::exp(-kB * ti) + kC + noise * std::sin(1.7 * i + 0.3));
    }
  }
};

// Fit of a exp(-b t) + c to `data` (which must outlive the problem).
inline BoundedLeastSquaresProblem decay_problem(const DecayData& data) {
  BoundedLeastSquaresProblem problem;
  problem.parameter_names = {"a", "b", "c"};
  problem.initial = {1.0, 0.5, 0.0};  // c starts at 0: exercises the typical-value fallback
  problem.lower = {0.0, 0.01, -5.0};
  problem.upper = {10.0, 10.0, 5.0};
  problem.residual_count = data.t.size();
  problem.residuals = [&data](std::span<const double> x, std::span<double> r) {
    for (std::size_t k = 0; k < data.t.size(); ++k) {
      r[k] = x[0] * std::exp(-x[1] * data.t[k]) + x[2] - data.y[k];
    }
    return true;
  };
  return problem;
}

// Rosenbrock's function as residuals (10 (x2 - x1²), 1 - x1), from the classic start
// (-1.2, 1); minimum 0 at (1, 1).
inline BoundedLeastSquaresProblem rosenbrock_problem() {
  BoundedLeastSquaresProblem problem;
  problem.parameter_names = {"x1", "x2"};
  problem.initial = {-1.2, 1.0};
  problem.lower = {-5.0, -5.0};
  problem.upper = {5.0, 5.0};
  problem.residual_count = 2;
  problem.residuals = [](std::span<const double> x, std::span<double> r) {
    r[0] = 10.0 * (x[1] - x[0] * x[0]);
    r[1] = 1.0 - x[0];
    return true;
  };
  return problem;
}

// Unconstrained optimum (3, -2); the box caps x1 at 2, so the solution is on x1 = 2. Sets
// *outside_box when the model is evaluated outside [lower, upper].
inline BoundedLeastSquaresProblem active_bound_problem(bool* outside_box) {
  BoundedLeastSquaresProblem problem;
  problem.parameter_names = {"x1", "x2"};
  problem.initial = {0.5, 0.0};
  problem.lower = {0.0, -10.0};
  problem.upper = {2.0, 10.0};
  problem.residual_count = 3;
  problem.residuals = [outside_box](std::span<const double> x, std::span<double> r) {
    if (x[0] < 0.0 || x[0] > 2.0 || x[1] < -10.0 || x[1] > 10.0) {
      *outside_box = true;
    }
    r[0] = x[0] - 3.0;
    r[1] = x[1] + 2.0;
    r[2] = 0.5 * (x[0] * x[1] + 6.0);  // couples the two: zero at (3, -2) too
    return true;
  };
  return problem;
}

// One residual r = e^x - e^1.5 (root x = 1.5) on x in [-5, 10], starting at `initial`; valid
// everywhere (the tests below make x > 2 an invalid region).
inline BoundedLeastSquaresProblem exponential_root_problem(double initial) {
  BoundedLeastSquaresProblem problem;
  problem.parameter_names = {"x"};
  problem.initial = {initial};
  problem.lower = {-5.0};
  problem.upper = {10.0};
  problem.residual_count = 1;
  problem.residuals = [](std::span<const double> x, std::span<double> r) {
    r[0] = std::exp(x[0]) - std::exp(1.5);
    return true;
  };
  return problem;
}

// exponential_root_problem from x = 0, invalid (returns false) for x > 2, counting those
// calls in *invalid_calls. The Gauss–Newton step from 0 lands at x ≈ 3.5, in the invalid
// region, so a solver must shorten it to reach x = 1.5.
inline BoundedLeastSquaresProblem invalid_region_problem(int* invalid_calls) {
  BoundedLeastSquaresProblem problem = exponential_root_problem(0.0);
  problem.residuals = [invalid_calls](std::span<const double> x, std::span<double> r) {
    if (x[0] > 2.0) {
      ++*invalid_calls;
      return false;
    }
    r[0] = std::exp(x[0]) - std::exp(1.5);
    return true;
  };
  return problem;
}

// exponential_root_problem from x = 3, invalid for x > 2: the initial point is unevaluable.
inline BoundedLeastSquaresProblem unevaluable_start_problem() {
  BoundedLeastSquaresProblem problem = exponential_root_problem(3.0);
  problem.residuals = [](std::span<const double> x, std::span<double> r) {
    r[0] = std::exp(x[0]) - std::exp(1.5);
    return x[0] <= 2.0;
  };
  return problem;
}

// `problem` whose residual function throws std::runtime_error(message) from its call number
// successful_calls + 1 on (each copy of the problem counts its own calls).
inline BoundedLeastSquaresProblem throwing_after(BoundedLeastSquaresProblem problem,
                                                 int successful_calls, std::string message) {
  problem.residuals = [fitting = std::move(problem.residuals), successful_calls,
                       message = std::move(message),
                       calls = 0](std::span<const double> x, std::span<double> r) mutable {
    if (++calls > successful_calls) {
      throw std::runtime_error(message);
    }
    return fitting(x, r);
  };
  return problem;
}

// Only the sum x1 + x2 is identifiable: JᵀJ is singular. Least squares in s = x1 + x2 gives
// s = (1·1 + 2·1.9) / (1 + 4) = 0.96.
inline BoundedLeastSquaresProblem rank_deficient_problem() {
  BoundedLeastSquaresProblem problem;
  problem.parameter_names = {"x1", "x2"};
  problem.initial = {0.3, 0.3};
  problem.lower = {-1.0, -1.0};
  problem.upper = {1.0, 1.0};
  problem.residual_count = 3;
  problem.residuals = [](std::span<const double> x, std::span<double> r) {
    r[0] = x[0] + x[1] - 1.0;
    r[1] = 2.0 * (x[0] + x[1]) - 1.9;
    r[2] = 0.1;
    return true;
  };
  return problem;
}

// y = alpha + beta t + e with a fixed, known noise sequence of standard deviation sigma, and
// its ordinary-least-squares fit in closed form: with s² = RSS / (m - 2) and Sxx = Σ (t - t̄)²,
// se(beta) = sqrt(s² / Sxx), se(alpha) = sqrt(s² (1/m + t̄² / Sxx)).
struct LinearFitData {
  static constexpr double kAlpha = 1.5;
  static constexpr double kBeta = -0.75;
  static constexpr double kSigma = 0.05;
  static constexpr std::size_t kPoints = 25;
  std::vector<double> t = std::vector<double>(kPoints);
  std::vector<double> y = std::vector<double>(kPoints);
  double alpha_hat = 0.0, beta_hat = 0.0;  // closed-form fit
  double rss = 0.0;                        // its residual sum of squares (unweighted)
  double se_alpha = 0.0, se_beta = 0.0;    // its standard errors

  LinearFitData() {
    for (std::size_t i = 0; i < kPoints; ++i) {
      t[i] = 0.4 * static_cast<double>(i);
      const double noise = kSigma * std::sqrt(2.0) * std::sin(2.3 * static_cast<double>(i) + 0.4);
      y[i] = kAlpha + kBeta * t[i] + noise;
    }
    double t_mean = 0.0, y_mean = 0.0;
    for (std::size_t i = 0; i < kPoints; ++i) {
      t_mean += t[i] / kPoints;
      y_mean += y[i] / kPoints;
    }
    double sxx = 0.0, sxy = 0.0;
    for (std::size_t i = 0; i < kPoints; ++i) {
      sxx += (t[i] - t_mean) * (t[i] - t_mean);
      sxy += (t[i] - t_mean) * (y[i] - y_mean);
    }
    beta_hat = sxy / sxx;
    alpha_hat = y_mean - beta_hat * t_mean;
    for (std::size_t i = 0; i < kPoints; ++i) {
      const double e = y[i] - alpha_hat - beta_hat * t[i];
      rss += e * e;
    }
    const double s2 = rss / static_cast<double>(kPoints - 2);
    se_beta = std::sqrt(s2 / sxx);
    se_alpha = std::sqrt(s2 * (1.0 / kPoints + t_mean * t_mean / sxx));
  }

  // The fit of (alpha, beta) from (0, 0), residuals weighted by 1/sigma (the data must
  // outlive the problem).
  BoundedLeastSquaresProblem problem() const {
    BoundedLeastSquaresProblem fit;
    fit.parameter_names = {"alpha", "beta"};
    fit.initial = {0.0, 0.0};
    fit.lower = {-10.0, -10.0};
    fit.upper = {10.0, 10.0};
    fit.residual_count = kPoints;
    fit.residuals = [this](std::span<const double> x, std::span<double> r) {
      for (std::size_t i = 0; i < kPoints; ++i) {
        r[i] = (x[0] + x[1] * t[i] - y[i]) / kSigma;
      }
      return true;
    };
    return fit;
  }
};

// Invalid variants of decay_problem(data), parameters renamed k_c, k_phi, n so that the
// messages name them.
struct InvalidProblems {
  BoundedLeastSquaresProblem crossed;       // lower = upper for k_phi
  BoundedLeastSquaresProblem outside;       // initial n outside its bounds
  BoundedLeastSquaresProblem not_a_number;  // NaN lower bound of k_c
  BoundedLeastSquaresProblem two_errors;    // crossed and outside at once
};

inline InvalidProblems invalid_problems(const DecayData& data) {
  InvalidProblems invalid;
  invalid.crossed = decay_problem(data);
  invalid.crossed.parameter_names = {"k_c", "k_phi", "n"};
  invalid.crossed.lower[1] = 3.0;
  invalid.crossed.upper[1] = 3.0;

  invalid.outside = decay_problem(data);
  invalid.outside.parameter_names = {"k_c", "k_phi", "n"};
  invalid.outside.initial[2] = 7.0;

  invalid.not_a_number = decay_problem(data);
  invalid.not_a_number.parameter_names = {"k_c", "k_phi", "n"};
  invalid.not_a_number.lower[0] = std::numeric_limits<double>::quiet_NaN();

  invalid.two_errors = invalid.crossed;
  invalid.two_errors.initial[2] = 7.0;
  return invalid;
}

// Options with two errors for a 3-parameter problem: tolerance 0 and a negative typical value
// for the second parameter.
inline LeastSquaresOptions invalid_options() {
  LeastSquaresOptions options;
  options.tolerance = 0.0;
  options.typical_values = {1.0, -1.0, 1.0};
  return options;
}

// Message of the std::invalid_argument thrown by solve(problem, options), or "no exception".
template <class Solve>
std::string message_of(Solve solve, const BoundedLeastSquaresProblem& problem,
                       const LeastSquaresOptions& options = {}) {
  try {
    solve(problem, options);
  } catch (const std::invalid_argument& error) {
    return std::string(error.what());
  }
  return std::string("no exception");
}

// What stdout and stderr received.
struct CapturedOutput {
  std::string out;
  std::string err;
};

// Output of `solve` on a successful fit (decay), an iteration-limited one (Rosenbrock, 2
// iterations), an unevaluable start and a throwing residual function, all captured.
template <class Solve>
CapturedOutput output_of_typical_solves(Solve solve) {
  const DecayData data;
  BoundedLeastSquaresProblem unevaluable = rosenbrock_problem();
  unevaluable.residuals = [](std::span<const double>, std::span<double>) { return false; };
  BoundedLeastSquaresProblem throwing = rosenbrock_problem();
  throwing.residuals = [](std::span<const double>, std::span<double>) -> bool {
    throw std::runtime_error("model failure");
  };
  LeastSquaresOptions defaults;
  LeastSquaresOptions two_iterations;
  two_iterations.max_iterations = 2;
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  solve(decay_problem(data), defaults);
  solve(rosenbrock_problem(), two_iterations);
  solve(unevaluable, defaults);
  solve(throwing, defaults);
  CapturedOutput output;
  output.out = testing::internal::GetCapturedStdout();
  output.err = testing::internal::GetCapturedStderr();
  return output;
}

inline bool bit_identical(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

inline bool bit_identical(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

// Every field of two results, bit for bit.
inline void expect_bit_identical(const LeastSquaresResult& a, const LeastSquaresResult& b) {
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.message, b.message);
  EXPECT_TRUE(bit_identical(a.x, b.x));
  EXPECT_TRUE(bit_identical(a.residuals, b.residuals));
  EXPECT_TRUE(bit_identical(a.cost, b.cost));
  EXPECT_TRUE(bit_identical(a.standard_errors, b.standard_errors));
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.residual_evaluations, b.residual_evaluations);
}

}  // namespace roverlab::optimize::test
