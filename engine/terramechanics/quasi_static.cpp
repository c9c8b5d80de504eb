// Quasi-static force balance F_z(z) = W (see quasi_static.hpp).
#include "engine/terramechanics/quasi_static.hpp"

#include <cmath>
#include <limits>
#include <utility>

#include "engine/terramechanics/constants.hpp"

namespace roverlab::terramechanics {
namespace {

// First trial sinkage of the outward bracket search, as a fraction of the radius; doubling
// from here reaches the axle in about 10 steps.
constexpr double kInitialBracketFraction = 1.0 / 1024.0;
// The deepest sinkage tried, as a fraction of the radius (theta_f just below 90 deg).
constexpr double kDeepestFraction = 1.0 - 1e-9;

}  // namespace

QuasiStaticResult solve_quasi_static(const WheelGeometry& wheel, const SoilParameters& soil,
                                     const EffectSet& effects, double slip, double slip_angle_rad,
                                     double vertical_load_N, const SoilMemory& memory,
                                     const GaussLegendreRule& rule) {
  QuasiStaticResult result{};
  const double r = wheel.radius_m;
  ContactState state{};
  state.slip = slip;
  state.slip_angle_rad = slip_angle_rad;
  auto residual = [&](double z_m, WheelSoilForces* forces) {
    state.sinkage_m = z_m;
    const WheelSoilForces f = evaluate_wheel_soil(wheel, soil, effects, state, memory, rule);
    ++result.evaluations;
    if (forces != nullptr) *forces = f;
    return f.normal_force_N - vertical_load_N;
  };

  // Bracket: F_z(0) = 0 < W; double z until F_z >= W or the axle is reached (at most
  // kQuasiStaticMaxBracketSteps doublings).
  double lo = 0.0;
  double f_lo = -vertical_load_N;
  double hi = kInitialBracketFraction * r;
  double f_hi = residual(hi, nullptr);
  for (int step = 0; f_hi < 0.0; ++step) {
    if (step == kQuasiStaticMaxBracketSteps) {
      result.status = QuasiStaticStatus::not_converged;
      result.sinkage_m = hi;
      residual(hi, &result.forces);
      return result;
    }
    lo = hi;
    f_lo = f_hi;
    if (hi >= kDeepestFraction * r) {
      result.status = QuasiStaticStatus::no_equilibrium;
      result.sinkage_m = hi;
      residual(hi, &result.forces);
      return result;
    }
    hi = std::min(2.0 * hi, kDeepestFraction * r);
    f_hi = residual(hi, nullptr);
  }

  // Brent's method on [lo, hi] (inverse quadratic interpolation with bisection safeguard).
  double a = lo, fa = f_lo, b = hi, fb = f_hi;
  double c = a, fc = fa, d = b - a, e = d;
  const double load_tolerance_N = kQuasiStaticLoadTolerance * vertical_load_N;
  for (int iteration = 0; iteration < kQuasiStaticMaxIterations; ++iteration) {
    if ((fb > 0.0) == (fc > 0.0)) {
      c = a;
      fc = fa;
      d = e = b - a;
    }
    if (std::abs(fc) < std::abs(fb)) {
      a = b; b = c; c = a;
      fa = fb; fb = fc; fc = fa;
    }
    // Bracket tolerance: machine precision at b plus a tiny absolute floor (Brent 1973).
    const double tol1 = 2.0 * std::numeric_limits<double>::epsilon() * std::abs(b) +
                        0.5 * kQuasiStaticSinkageTolerance_m;
    const double half = 0.5 * (c - b);
    if (std::abs(fb) <= load_tolerance_N || std::abs(half) <= tol1) {
      result.sinkage_m = b;
      residual(b, &result.forces);
      return result;
    }
    if (std::abs(e) >= tol1 && std::abs(fa) > std::abs(fb)) {
      double p, q;
      const double s_ratio = fb / fa;
      if (a == c) {
        p = 2.0 * half * s_ratio;
        q = 1.0 - s_ratio;
      } else {
        const double q_ratio = fa / fc;
        const double r_ratio = fb / fc;
        p = s_ratio * (2.0 * half * q_ratio * (q_ratio - r_ratio) - (b - a) * (r_ratio - 1.0));
        q = (q_ratio - 1.0) * (r_ratio - 1.0) * (s_ratio - 1.0);
      }
      if (p > 0.0) q = -q;
      p = std::abs(p);
      if (2.0 * p < std::min(3.0 * half * q - std::abs(tol1 * q),
                             std::abs(e * q))) {
        e = d;
        d = p / q;
      } else {
        d = half;
        e = d;
      }
    } else {
      d = half;
      e = d;
    }
    a = b;
    fa = fb;
    b += std::abs(d) > tol1 ? d : (half > 0.0 ? tol1 : -tol1);
    fb = residual(b, nullptr);
  }
  result.status = QuasiStaticStatus::not_converged;
  result.sinkage_m = b;
  residual(b, &result.forces);
  return result;
}

}  // namespace roverlab::terramechanics
