// Tuned and physical constants of the terramechanics module, each with unit and reason.
#pragma once

namespace roverlab::terramechanics {

/// Standard gravity [m/s^2] (ISO 80000-3); the soil weight term of bulldozing and grouser
/// passive pressure uses it. Planetary gravity enters through the load, not the soil weight:
/// the weight terms are small against the surcharge terms for rover wheels.
inline constexpr double kStandardGravity_m_s2 = 9.80665;

/// Default Gauss–Legendre nodes per contact region (rear theta_r..theta_m, front
/// theta_m..theta_f; in skid the region holding the sign change of j_x is split in two).
/// Chosen by tests/engine/terramechanics/wheel_soil_convergence_test.cpp: over 4 soils
/// (n = 0.5 to 1.33), sinkage 1-60 % of r, slips -1..0.9 and rebound 0/0.3, 8 nodes stay within
/// 0.028 % of a 8000-interval composite Simpson reference on DP, T and F_z (target 0.1 %);
/// 10 nodes give 0.015 %, 6 give 0.062 %.
inline constexpr int kDefaultNodesPerRegion = 8;

/// Relative tolerance on the vertical force balance F_z = W of the quasi-static solver [-].
inline constexpr double kQuasiStaticLoadTolerance = 1e-10;
/// Absolute floor of the quasi-static bracket width [m]; the bracket otherwise closes to
/// machine precision at the root, so the load tolerance decides.
inline constexpr double kQuasiStaticSinkageTolerance_m = 1e-15;
/// Iteration cap of the bracketing solver; Brent needs ~10–20 on these smooth monotone curves.
inline constexpr int kQuasiStaticMaxIterations = 200;
/// Step cap of the quasi-static solver's outward bracket search (doubling the trial sinkage
/// from r/1024 reaches the axle in 11 steps). A radius whose r/1024 underflows (r = 5e-324)
/// never grows the bracket; the cap ends that search as not converged instead of spinning.
inline constexpr int kQuasiStaticMaxBracketSteps = 64;

/// Grouser height [m], 0 to 1 m: rover grousers are 5–20 mm tall (the RCAST paper's wheels,
/// MER, ExoMars); a metre is far beyond any wheel, and the bound keeps the shear radius
/// r + h_g, and the trapped-soil thrust it scales, finite.
inline constexpr double kMaxGrouserHeight_m = 1.0;
/// Grousers per wheel [-], 0 to 1000 (rover wheels carry 0–40).
inline constexpr int kMaxGrouserCount = 1000;

}  // namespace roverlab::terramechanics
