// The single-wheel testbed study (RCAST paper §3–4): one wheel, one soil, one vertical load,
// a list of slips (driving and skid), slip angles and passes; each (slip angle, slip, pass) is
// one case. Modes: quasi_static (force balance F_z = W per point, docs/model.md §3) and dynamic
// (an ODE wheel on a carriage carrying the load, driven at the commanded slip until steady,
// the last seconds averaged as the paper's testbed did; engine/rig).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "engine/rig/single_wheel_rig.hpp"
#include "engine/terramechanics/quadrature.hpp"
#include "studies/case_deadline.hpp"
#include "studies/model_fields.hpp"
#include "studies/study.hpp"

namespace roverlab::studies {

enum class SingleWheelMode { quasi_static, dynamic };

/// The validated, immutable input of a single-wheel study (SI inside).
struct SingleWheelSpec {
  std::string description;
  tm::WheelGeometry wheel{};
  SoilSpec soil{};
  /// Vertical load W [N] > 0.
  double vertical_load_N = 0.0;
  /// Slip ratios [-], each in [-1, 1] (dynamic mode: below 1).
  std::vector<double> slips;
  /// Slip angles [rad], each in (-90, 90) deg; input key slip_angle_deg (number or array).
  std::vector<double> slip_angles_rad{0.0};
  /// Passes of the wheel over its own rut [-] in [1, 100]; each pass is a case.
  int passes = 1;
  SingleWheelMode mode = SingleWheelMode::quasi_static;
  tm::EffectSet effects{};
  ModelSettings model{};
  rig::DynamicRigSettings dynamic{};
  /// "time_limit_s": wall-clock limit of one case [s], > 0 (studies/case_deadline.hpp).
  double time_limit_s = TimeLimits::kDefault_s;
};

/// Metric columns of a single-wheel case, in order (see SingleWheelStudy::metric_columns).
enum class SingleWheelMetric : std::size_t {
  drawbar_pull_N,
  torque_Nm,
  sinkage_m,
  lateral_force_N,
  normal_force_N,
  entry_angle_rad,
  exit_angle_rad,
  max_stress_angle_rad,
  max_normal_stress_Pa,
  thrust_N,
  compaction_resistance_N,
  bulldozing_resistance_N,
  rolling_resistance_N,
  side_wall_force_N,
  rut_depth_before_m,
  total_sinkage_m,
  achieved_slip,
  drawbar_pull_std_N,
  count,
};

class SingleWheelStudy final : public Study {
 public:
  SingleWheelStudy(SingleWheelSpec spec, std::string input_file);

  [[nodiscard]] std::string_view type() const override { return "single_wheel"; }
  [[nodiscard]] input::Json resolved() const override;
  [[nodiscard]] std::size_t case_count() const override;
  [[nodiscard]] const std::vector<ColumnInfo>& parameter_columns() const override;
  [[nodiscard]] const std::vector<ColumnInfo>& label_columns() const override;
  [[nodiscard]] const std::vector<ColumnInfo>& metric_columns() const override;
  /// None: a single-wheel case is one equilibrium (quasi-static) or an average (dynamic).
  [[nodiscard]] const std::vector<ColumnInfo>& series_columns() const override;
  [[nodiscard]] std::vector<CsvColumn> csv_columns() const override;
  [[nodiscard]] std::vector<double> case_parameters(std::size_t i) const override;
  [[nodiscard]] std::vector<std::string> case_labels(std::size_t i) const override;
  [[nodiscard]] input::Json case_resolved(std::size_t i) const override;
  [[nodiscard]] CaseOutcome run_case(std::size_t i) const override;

  [[nodiscard]] const SingleWheelSpec& spec() const { return spec_; }

 private:
  struct CaseIndex {
    std::size_t slip_angle;
    std::size_t slip;
    int pass;  // 1-based
  };
  [[nodiscard]] CaseIndex index(std::size_t i) const;
  [[nodiscard]] CaseOutcome run_quasi_static(const CaseIndex& c, const CaseDeadline& deadline) const;
  [[nodiscard]] CaseOutcome run_dynamic(const CaseIndex& c, const CaseDeadline& deadline) const;

  /// The resolved document, built from spec_ (once: the writer asks for it for every case).
  [[nodiscard]] input::Json make_resolved() const;

  SingleWheelSpec spec_;
  std::string input_file_;
  tm::GaussLegendreRule rule_;
  input::Json resolved_;
};

/// Parses a single-wheel study document (throws input::InputErrors with every error).
[[nodiscard]] std::unique_ptr<Study> parse_single_wheel(const input::Json& document,
                                                        const std::string& file);
/// The same, returning the concrete spec (for tests and tools).
[[nodiscard]] SingleWheelSpec read_single_wheel_spec(const input::Json& document,
                                                     const std::string& file);

}  // namespace roverlab::studies
