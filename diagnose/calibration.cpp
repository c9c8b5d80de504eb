// Calibration by bounded weighted least squares (see calibration.hpp).
#include "diagnose/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <tuple>

#include "optimize/least_squares.hpp"
#include "optimize/levenberg_marquardt.hpp"

namespace roverlab::diagnose {
namespace {

constexpr double kForceFloorFractionOfLoad = 0.01;  // 1 % of load (CMU-like noise)
constexpr double kSinkageFloor_m = 0.0005;          // 0.5 mm (CMU-like noise)
constexpr double kTorqueLeverArm_m = 0.05;          // torque floor = force floor * 5 cm
// Grouping resolution of repeats: slips closer than this are the same commanded slip.
constexpr double kSlipGroupResolution = 0.005;
constexpr double kSlipAngleGroupResolution_deg = 0.5;
// A prediction failure costs this many sigmas (keeps the optimizer away from such regions
// without making the residual vector change length).
constexpr double kFailedPointResidual = 1e3;


double median(std::vector<double> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

}  // namespace

std::array<double, 4> uncertainty_floor(const MeasuredData& data) {
  std::vector<double> loads;
  for (const auto& p : data.points) loads.push_back(p.vertical_load_N);
  const double force_floor_N = kForceFloorFractionOfLoad * median(loads);
  std::array<double, 4> floor{};
  floor[channel_index(Channel::drawbar_pull_N)] = force_floor_N;
  floor[channel_index(Channel::lateral_force_N)] = force_floor_N;
  floor[channel_index(Channel::torque_Nm)] = force_floor_N * kTorqueLeverArm_m;
  floor[channel_index(Channel::sinkage_m)] = kSinkageFloor_m;
  return floor;
}

ChannelUncertainty estimate_uncertainty(const MeasuredData& data) {
  using Key = std::tuple<long, long, int, std::string>;
  std::map<Key, std::vector<const MeasuredPoint*>> groups;
  for (const auto& p : data.points) {
    groups[{std::lround(p.slip / kSlipGroupResolution),
            std::lround(p.slip_angle_deg / kSlipAngleGroupResolution_deg), p.pass, p.wheel}]
        .push_back(&p);
  }
  const std::array<double, 4> floor = uncertainty_floor(data);
  ChannelUncertainty result;
  for (const Channel c : kAllChannels) {
    const std::size_t k = channel_index(c);
    double sum_squares = 0.0;
    int degrees_of_freedom = 0;
    int used_groups = 0;
    for (const auto& [key, members] : groups) {
      std::vector<double> values;
      for (const MeasuredPoint* p : members) {
        if (std::isfinite(p->values[k])) values.push_back(p->values[k]);
      }
      if (values.size() < 2) continue;
      double mean = 0.0;
      for (const double v : values) mean += v;
      mean /= static_cast<double>(values.size());
      for (const double v : values) sum_squares += (v - mean) * (v - mean);
      degrees_of_freedom += static_cast<int>(values.size()) - 1;
      ++used_groups;
    }
    const double pooled =
        degrees_of_freedom > 0 ? std::sqrt(sum_squares / degrees_of_freedom) : 0.0;
    result.sigma[k] = std::max(pooled, floor[k]);
    result.origin[k] = degrees_of_freedom == 0
                           ? "floor (no repeated trials)"
                           : (pooled >= floor[k] ? "pooled repeats of " +
                                                       std::to_string(used_groups) + " groups"
                                                 : "floor (repeats agree within it)");
  }
  return result;
}

FitQuality evaluate_fit(const SingleWheelModel& model, const std::vector<MeasuredPoint>& points,
                        const ChannelUncertainty& uncertainty, const std::array<bool, 4>& use,
                        const tm::GaussLegendreRule& rule) {
  FitQuality quality;
  std::array<double, 4> sum_squares{};
  double normalized_sum = 0.0;
  int normalized_count = 0;
  for (const MeasuredPoint& p : points) {
    const Prediction prediction = predict_point(model, p, rule);
    if (!prediction.ok) quality.failed_lines.push_back(p.line);
    for (const Channel c : kAllChannels) {
      const std::size_t k = channel_index(c);
      if (!use[k] || !std::isfinite(p.values[k]) || !prediction.ok) continue;
      const double residual = prediction.values[k] - p.values[k];
      sum_squares[k] += residual * residual;
      ++quality.count[k];
      normalized_sum += (residual / uncertainty.sigma[k]) * (residual / uncertainty.sigma[k]);
      ++normalized_count;
    }
  }
  for (std::size_t k = 0; k < 4; ++k) {
    quality.rmse[k] = quality.count[k] > 0 ? std::sqrt(sum_squares[k] / quality.count[k])
                                           : std::numeric_limits<double>::quiet_NaN();
  }
  quality.gap = normalized_count > 0 ? std::sqrt(normalized_sum / normalized_count)
                                     : std::numeric_limits<double>::quiet_NaN();
  return quality;
}

CalibrationResult calibrate(const SingleWheelModel& start,
                            const std::vector<FreeParameter>& parameters,
                            const std::vector<MeasuredPoint>& points,
                            const ChannelUncertainty& uncertainty, const std::array<bool, 4>& use,
                            const tm::GaussLegendreRule& rule, Solver solver) {
  if (parameters.empty()) {  // a fixed model: nothing to fit, only its quality
    CalibrationResult fixed;
    fixed.converged = true;
    fixed.message = "no free parameters";
    fixed.model = start;
    fixed.quality = evaluate_fit(start, points, uncertainty, use, rule);
    return fixed;
  }
  optimize::BoundedLeastSquaresProblem problem;
  optimize::LeastSquaresOptions options;
  for (const FreeParameter& p : parameters) {
    const double current = get_model_parameter(start, p.key);  // throws on an unknown key
    if (!(p.lower < p.upper)) {
      throw std::invalid_argument("empty bounds for " + p.key);
    }
    double initial = std::isnan(p.initial) ? current : p.initial;
    if (std::isnan(initial)) initial = 0.5 * (p.lower + p.upper);
    initial = std::clamp(initial, p.lower, p.upper);
    problem.parameter_names.push_back(p.key);
    problem.initial.push_back(initial);
    problem.lower.push_back(p.lower);
    problem.upper.push_back(p.upper);
    // Scale each parameter by its bound width so that cohesion (Pa) and moduli (m) are
    // comparable for the optimiser.
    options.typical_values.push_back(std::max(std::abs(initial), 0.1 * (p.upper - p.lower)));
  }
  // Residual layout: for each point, each used channel with a measured value.
  std::vector<std::pair<std::size_t, std::size_t>> slots;  // (point, channel)
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (const Channel c : kAllChannels) {
      const std::size_t k = channel_index(c);
      if (use[k] && std::isfinite(points[i].values[k])) slots.emplace_back(i, k);
    }
  }
  problem.residual_count = slots.size();
  problem.residuals = [&](std::span<const double> x, std::span<double> residuals) {
    SingleWheelModel model = start;
    for (std::size_t j = 0; j < parameters.size(); ++j) {
      set_model_parameter(model, parameters[j].key, x[j]);
    }
    std::size_t slot = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Prediction prediction = predict_point(model, points[i], rule);
      while (slot < slots.size() && slots[slot].first == i) {
        const std::size_t k = slots[slot].second;
        residuals[slot] = prediction.ok
                              ? (prediction.values[k] - points[i].values[k]) / uncertainty.sigma[k]
                              : kFailedPointResidual;
        ++slot;
      }
    }
    return true;
  };
  const optimize::LeastSquaresResult solved =
      solver == Solver::ipopt ? optimize::solve_bounded_least_squares(problem, options)
                              : optimize::solve_bounded_levenberg_marquardt(problem, options);

  CalibrationResult result;
  result.converged = solved.status == optimize::LeastSquaresStatus::converged;
  result.message = std::string(optimize::to_string(solved.status)) +
                   (solved.message.empty() ? "" : ": " + solved.message);
  result.model = start;
  result.values = solved.x;
  result.standard_errors = solved.standard_errors;
  for (std::size_t j = 0; j < parameters.size() && j < solved.x.size(); ++j) {
    set_model_parameter(result.model, parameters[j].key, solved.x[j]);
  }
  result.quality = evaluate_fit(result.model, points, uncertainty, use, rule);
  return result;
}

}  // namespace roverlab::diagnose
