// Calibration of single-wheel model parameters against measurements: bounded weighted least
// squares on Ipopt (optimize/least_squares), residuals divided by the measurement uncertainty
// of their channel. The same "gap" measure is used by the diagnosis (docs/architecture.md).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "diagnose/measured_data.hpp"
#include "diagnose/single_wheel_model.hpp"

namespace roverlab::diagnose {

/// Measurement uncertainty (one standard deviation) per channel, in the channel's unit.
struct ChannelUncertainty {
  std::array<double, 4> sigma{};
  /// How each sigma was obtained ("pooled repeats (n groups)", "floor", ...).
  std::array<std::string, 4> origin;
};

/// Floors of the uncertainty per channel, used when repeats are too few or agree too well to
/// estimate the scatter: 1 % of the median vertical load on forces, 0.5 mm on sinkage, 1 % of
/// load times a 0.05 m lever arm on torque (the measurement noise the diagnosis issue states
/// for the CMU testbed).
[[nodiscard]] std::array<double, 4> uncertainty_floor(const MeasuredData& data);

/// Pooled within-group standard deviation of repeated trials, grouping points by (slip to
/// 0.005, slip angle to 0.5 deg, pass, wheel); max with uncertainty_floor(). Groups of one
/// point contribute nothing.
[[nodiscard]] ChannelUncertainty estimate_uncertainty(const MeasuredData& data);

/// A parameter to calibrate: a model_parameter_keys() name with its bounds.
struct FreeParameter {
  std::string key;
  double lower = 0.0;
  double upper = 0.0;
  /// Start value; NaN = the model's current value (clamped into the bounds is an error).
  double initial = std::numeric_limits<double>::quiet_NaN();
};

struct FitQuality {
  /// Root-mean-square residual per channel, in the channel's unit (NaN if unused).
  std::array<double, 4> rmse{};
  /// Points used per channel.
  std::array<int, 4> count{};
  /// The gap: sqrt(mean over all used (point, channel) of (residual / sigma_channel)^2), unit-free.
  double gap = 0.0;
  /// Points where the model had no equilibrium (counted as missing, listed by line).
  std::vector<int> failed_lines;
};

struct CalibrationResult {
  bool converged = false;
  std::string message;
  SingleWheelModel model;               // with the calibrated values
  std::vector<double> values;           // per FreeParameter
  std::vector<double> standard_errors;  // per FreeParameter (NaN where undefined)
  FitQuality quality;
};

/// Residual-based fit quality of `model` on `points` for the channels in `use`.
[[nodiscard]] FitQuality evaluate_fit(const SingleWheelModel& model,
                                      const std::vector<MeasuredPoint>& points,
                                      const ChannelUncertainty& uncertainty,
                                      const std::array<bool, 4>& use,
                                      const tm::GaussLegendreRule& rule);

enum class Solver {
  /// Ipopt (interior point, Gauss–Newton Hessian); serialised process-wide (MUMPS).
  ipopt,
  /// Bounded Levenberg–Marquardt; thread-safe, so folds and candidates run in parallel.
  levenberg_marquardt,
};

/// Fits the free parameters to the points (channels in `use`), starting from `start` (a
/// parameter's start is its FreeParameter::initial, else the model's value, else the middle of
/// its bounds; a start outside the bounds is clamped into them).
/// No parameters: the start model unchanged, with its fit quality (converged).
/// Throws std::invalid_argument for an unknown key or empty bounds.
[[nodiscard]] CalibrationResult calibrate(const SingleWheelModel& start,
                                          const std::vector<FreeParameter>& parameters,
                                          const std::vector<MeasuredPoint>& points,
                                          const ChannelUncertainty& uncertainty,
                                          const std::array<bool, 4>& use,
                                          const tm::GaussLegendreRule& rule,
                                          Solver solver = Solver::ipopt);

}  // namespace roverlab::diagnose
