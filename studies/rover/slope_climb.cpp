// Slope-climbing study (see slope_climb.hpp).
// Blocks:
//  [S1] reading and validation (every error at once, JSON Pointer paths);
//  [S2] columns, resolved JSON;
//  [S3] one case: build the rover on the slope, settle with the brakes on, drive, measure.
#include "studies/rover/slope_climb.hpp"
#include "engine/terramechanics/units.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Dense>

namespace roverlab::studies {
namespace {

using input::ErrorSink;
using input::FieldReader;
using input::FieldWriter;
using input::Json;
using Eigen::Vector3d;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using terramechanics::kDegPerRad;
constexpr std::size_t kMetricCount = static_cast<std::size_t>(SlopeClimbMetric::count);

CaseOutcome failed(CaseStatus status, std::string message, double simulated_time_s) {
  CaseOutcome outcome;
  outcome.status = status;
  outcome.message = std::move(message);
  outcome.metrics.assign(kMetricCount, kNaN);
  outcome.metrics[static_cast<std::size_t>(SlopeClimbMetric::success)] = 0.0;
  outcome.metrics[static_cast<std::size_t>(SlopeClimbMetric::simulated_time_s)] = simulated_time_s;
  return outcome;
}

std::string describe_case(double slope_rad) {
  return "slope " + input::format_number(slope_rad * kDegPerRad) + " deg";
}

}  // namespace

SlopeClimbSpec read_slope_climb_spec(const Json& document, const std::string& file) {
  ErrorSink sink(file);
  SlopeClimbSpec spec;
  FieldReader reader(document, "", sink);
  std::string study;
  reader.text("study", study, true);
  if (const Json* type = reader.member("study"); type != nullptr && study != "slope_climb") {
    sink.add("/study", "\"slope_climb\"", input::describe_value(*type));
  }
  read_rover_common(reader, RoverCommonDefaults{}, spec.common);
  std::vector<double> slopes_deg;
  // [S1] a number or a non-empty array of numbers (as single_wheel's slips)
  reader.number_list("slope_deg", slopes_deg, Range::closed(0.0, SlopeClimbLimits::kMaxSlope_deg),
                     "deg", true, true);
  for (const double deg : slopes_deg) spec.slopes_rad.push_back(deg / kDegPerRad);
  reader.finish();
  if (sink.empty()) check_rover_common(spec.common, sink);
  sink.throw_if_any();
  spec.common.rover_model = make_rover_model(spec.common);
  return spec;
}

std::unique_ptr<Study> parse_slope_climb(const Json& document, const std::string& file) {
  return std::make_unique<SlopeClimbStudy>(read_slope_climb_spec(document, file), file);
}

SlopeClimbStudy::SlopeClimbStudy(SlopeClimbSpec spec, std::string input_file)
    : spec_(std::move(spec)), input_file_(std::move(input_file)) {
  if (spec_.common.series.enabled()) {
    series_columns_ = rover_series_columns(spec_.common.rover.chassis.wheels.size());
  }
}

const std::vector<ColumnInfo>& SlopeClimbStudy::series_columns() const { return series_columns_; }

// [S2] Resolved JSON and columns.
Json SlopeClimbStudy::resolved() const {
  Json out;
  out["study"] = "slope_climb";
  write_rover_common(spec_.common, out);
  Json slopes = Json::array();
  for (const double rad : spec_.slopes_rad) slopes.push_back(rad * kDegPerRad);
  out["slope_deg"] = slopes;
  return out;
}

Json SlopeClimbStudy::case_resolved(std::size_t i) const {
  Json out = resolved();
  out["slope_deg"] = Json::array({spec_.slopes_rad[i] * kDegPerRad});
  return out;
}

const std::vector<ColumnInfo>& SlopeClimbStudy::parameter_columns() const {
  static const std::vector<ColumnInfo> columns = {
      {"slope_deg", "deg", "inclination of the soil plane"},
      {"heading_deg", "deg", "rover heading from the steepest ascent (0 uphill, 90 cross-hill)"},
      {"wheel_speed_rad_s", "rad/s", "commanded drive-motor speed (mean over the wheels)"},
      {"rim_speed_m_s", "m/s", "commanded rim speed omega r (mean over the wheels)"},
      {"duration_s", "s", "driving time after settling"}};
  return columns;
}

const std::vector<ColumnInfo>& SlopeClimbStudy::label_columns() const { return rover_label_columns(); }

const std::vector<ColumnInfo>& SlopeClimbStudy::metric_columns() const {
  static const std::vector<ColumnInfo> columns = {
      {"progress_m", "m",
       "displacement of the rover's centre of mass along the upslope direction during the drive"},
      {"heading_travel_m", "m",
       "displacement of the centre of mass along the commanded heading (in the slope plane)"},
      {"lateral_drift_m", "m",
       "displacement of the centre of mass in the plane, perpendicular to the heading (+ left)"},
      {"rim_travel_m", "m",
       "nominal travel: driving, mean rim speed omega r x drive time; a gait, its planned body "
       "travel (leg kinematics without slip)"},
      {"travel_ratio", "-", "heading_travel_m / rim_travel_m (1 - run-average slip)"},
      {"mean_slip", "-",
       "driving: wheel slip (docs/model.md §1, backward drift gives s > 1) averaged over the wheels "
       "driven forward and the steps of the last half; a gait: travel_slip"},
      {"travel_slip", "-",
       "1 - heading travel / nominal travel over the last half of the drive (body slip)"},
      {"mean_sinkage_m", "m", "sinkage averaged over the wheels in contact, last half of the drive"},
      {"max_sinkage_m", "m", "largest sinkage of any wheel at any step of the drive"},
      {"mean_speed_m_s", "m/s", "progress_m / drive time (mean speed along the slope)"},
      {"motor_work_J", "J",
       "shaft work of all motors, integral tau omega dt (see electrical_energy_J for the "
       "energy drawn)"},
      {"work_per_metre_J_m", "J/m", "motor_work_J / heading_travel_m (NaN if the travel <= 0)"},
      {"success", "-",
       "1 if heading_travel_m >= 0.5 rim_travel_m (the nominal travel), else 0"},
      {"simulated_time_s", "s", "simulated time: settling + drive (time of failure if failed)"},
      {"settle_displacement_m", "m",
       "upslope displacement of the centre of mass while settling with the brakes on (< 0: "
       "crept down)"},
      {"settle_speed_m_s", "m/s",
       "creep speed of the centre of mass over the last half of the settling (0 if no settling)"},
      {"slip_limited_fraction", "-",
       "fraction of wheel-steps (last half) whose slip left the law's domain [-1, 1] and was "
       "limited"},
      {"electrical_energy_J", "J", "electrical energy drawn by all motors during the drive"},
      {"soil_dissipation_J", "J", "energy absorbed by the soil (minus the soil wrench's work)"},
      {"mechanical_energy_change_J", "J", "potential + kinetic energy change of the rover"},
      {"min_tipover_margin_deg", "deg",
       "smallest force-angle tip-over margin during the drive (Papadopoulos & Rey 1996)"}};
  return columns;
}

std::vector<CsvColumn> SlopeClimbStudy::csv_columns() const {
  using S = CsvColumn::Source;
  auto metric = [](SlopeClimbMetric id) { return static_cast<std::size_t>(id); };
  return {{"rover", S::label, 0},
          {"soil", S::label, 1},
          {"locomotion", S::label, 2},
          {"slope_deg", S::parameter, 0},
          {"heading_deg", S::parameter, 1},
          {"rim_speed_m_s", S::parameter, 3},
          {"progress_m", S::metric, metric(SlopeClimbMetric::progress_m)},
          {"mean_slip", S::metric, metric(SlopeClimbMetric::mean_slip)},
          {"travel_slip", S::metric, metric(SlopeClimbMetric::travel_slip)},
          {"mean_sinkage_m", S::metric, metric(SlopeClimbMetric::mean_sinkage_m)},
          {"max_sinkage_m", S::metric, metric(SlopeClimbMetric::max_sinkage_m)},
          {"mean_speed_m_s", S::metric, metric(SlopeClimbMetric::mean_speed_m_s)},
          {"motor_work_J", S::metric, metric(SlopeClimbMetric::motor_work_J)},
          {"success", S::metric, metric(SlopeClimbMetric::success)}};
}

std::vector<double> SlopeClimbStudy::case_parameters(std::size_t i) const {
  const rover::ChassisSpec& c = spec_.common.rover.chassis;
  double omega = 0.0;
  for (const rover::WheelSpec& w : c.wheels) omega += spec_.common.drive.wheel_speed_rad_s(w.radius_m);
  const double count = static_cast<double>(std::max<std::size_t>(c.wheels.size(), 1));
  return {spec_.slopes_rad[i] * kDegPerRad, spec_.common.heading_rad * kDegPerRad, omega / count,
          mean_rim_speed_m_s(spec_.common), spec_.common.duration_s};
}

std::vector<std::string> SlopeClimbStudy::case_labels(std::size_t) const {
  return {spec_.common.rover.design, spec_.common.soil.name,
          locomotion::locomotion_name(spec_.common.locomotion)};
}

CaseOutcome SlopeClimbStudy::run_case(std::size_t i) const {
  try {
    return run(spec_.slopes_rad.at(i));
  } catch (const TimeLimitReached& reached) {
    return failed(CaseStatus::failed_time_limit,
                  std::string(reached.what()) + " (" + describe_case(spec_.slopes_rad.at(i)) + ")",
                  reached.simulated_time_s());
  } catch (const std::exception& error) {
    return failed(CaseStatus::failed_internal, std::string("internal error: ") + error.what(),
                  kNaN);
  }
}

// [S3] One case: the shared rover run (rover_run.hpp), its metrics in this study's columns.
CaseOutcome SlopeClimbStudy::run(double slope_rad) const {
  RunOptions options;
  options.slope_rad = slope_rad;
  RunMetrics r = run_rover(spec_.common, options);
  if (r.status != rover::RoverStatus::ok) {
    return failed(case_status(r.status), r.message + " (" + describe_case(slope_rad) + ")",
                  r.simulated_time_s);
  }
  std::vector<double> m(kMetricCount, kNaN);
  auto set = [&](SlopeClimbMetric id, double value) { m[static_cast<std::size_t>(id)] = value; };
  set(SlopeClimbMetric::progress_m, r.progress_m);
  set(SlopeClimbMetric::heading_travel_m, r.heading_travel_m);
  set(SlopeClimbMetric::lateral_drift_m, r.lateral_drift_m);
  set(SlopeClimbMetric::rim_travel_m, r.rim_travel_m);
  set(SlopeClimbMetric::travel_ratio,
      r.rim_travel_m > 0.0 ? r.heading_travel_m / r.rim_travel_m : kNaN);
  set(SlopeClimbMetric::mean_slip, r.mean_slip);
  set(SlopeClimbMetric::travel_slip, r.travel_slip);
  set(SlopeClimbMetric::mean_sinkage_m, r.mean_sinkage_m);
  set(SlopeClimbMetric::max_sinkage_m, r.max_sinkage_m);
  set(SlopeClimbMetric::mean_speed_m_s, r.progress_m / r.run_time_s);
  set(SlopeClimbMetric::motor_work_J, r.shaft_work_J);
  set(SlopeClimbMetric::work_per_metre_J_m,
      r.heading_travel_m > 0.0 ? r.shaft_work_J / r.heading_travel_m : kNaN);
  // Success: travel >= 50 % of the nominal travel (rim travel, or a gait's planned travel).
  const bool success =
      r.heading_travel_m >= SlopeClimbLimits::kSuccessTravelFraction * r.rim_travel_m;
  set(SlopeClimbMetric::success, success ? 1.0 : 0.0);
  set(SlopeClimbMetric::simulated_time_s, r.simulated_time_s);
  set(SlopeClimbMetric::settle_displacement_m, r.settle_displacement_m);
  set(SlopeClimbMetric::settle_speed_m_s, r.settle_speed_m_s);
  set(SlopeClimbMetric::slip_limited_fraction, r.slip_limited_fraction);
  set(SlopeClimbMetric::electrical_energy_J, r.electrical_energy_J);
  set(SlopeClimbMetric::soil_dissipation_J, r.soil_dissipation_J);
  set(SlopeClimbMetric::mechanical_energy_change_J, r.mechanical_energy_change_J);
  set(SlopeClimbMetric::min_tipover_margin_deg, r.min_tipover_margin_rad * kDegPerRad);

  CaseOutcome outcome;
  for (std::size_t k = 0; k < kMetricCount; ++k) {
    const bool may_be_nan = k == static_cast<std::size_t>(SlopeClimbMetric::work_per_metre_J_m) ||
                            k == static_cast<std::size_t>(SlopeClimbMetric::mean_slip) ||
                            k == static_cast<std::size_t>(SlopeClimbMetric::mean_sinkage_m) ||
                            k == static_cast<std::size_t>(SlopeClimbMetric::rim_travel_m) ||
                            k == static_cast<std::size_t>(SlopeClimbMetric::travel_ratio) ||
                            k == static_cast<std::size_t>(SlopeClimbMetric::travel_slip) ||
                            k == static_cast<std::size_t>(SlopeClimbMetric::min_tipover_margin_deg);
    if (!std::isfinite(m[k]) && !(may_be_nan && std::isnan(m[k]))) {
      return failed(CaseStatus::failed_nonfinite,
                    "non-finite metric " + metric_columns()[k].name + " (" +
                        describe_case(slope_rad) + ")",
                    r.simulated_time_s);
    }
  }
  outcome.metrics = std::move(m);
  outcome.series = std::move(r.series);
  return outcome;
}

}  // namespace roverlab::studies
