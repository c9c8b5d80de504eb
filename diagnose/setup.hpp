// The diagnosis setup file (docs/file-formats.md "Diagnosis setup"): the wheel, the soil's
// known values, the soil keys to calibrate with their bounds, the baseline effects and the
// candidate effects.
//
//   {"wheel": {...}, "soil": {...} | "name",
//    "calibrate": {"<soil key>": [lo, hi], ...},   (optional; absent or {} = a fixed baseline)
//    "baseline_effects": ["<id>", ...], "candidate_effects": ["<id>", ...],   (optional)
//    "effect_parameters": {"<id>": {<params>}},   (optional start values of effect parameters)
//    "uncertainty": {"<channel>": sigma, ...},    (optional stated noise, channel units)
//    "folds": N,                                   (optional, held-out groups, default 6)
//    "use": {"slip": [lo, hi], "slip_angle_deg": [lo, hi]}}   (optional point selection)
#pragma once

#include <array>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "diagnose/calibration.hpp"
#include "diagnose/measured_data.hpp"
#include "diagnose/single_wheel_model.hpp"
#include "engine/terramechanics/effects.hpp"
#include "studies/model_fields.hpp"

namespace roverlab::diagnose {

struct DiagnosisSetup {
  std::string file;
  SingleWheelModel model;                 // baseline effects switched on, known soil values
  std::string soil_name;
  std::vector<FreeParameter> calibrate;   // baseline free parameters
  std::vector<tm::EffectId> baseline_effects;
  std::vector<tm::EffectId> candidate_effects;  // after defaults and input checks
  /// Candidates left out by default, with the reason (e.g. "multipass: every point is pass 1").
  std::vector<std::string> excluded_candidates;
  std::array<std::optional<double>, 4> stated_uncertainty;
  int folds = 6;
  /// Points used: slip in this range and |slip angle| in this range (setup key "use").
  std::pair<double, double> slip_range{-1.0, 1.0};
  std::pair<double, double> slip_angle_range_deg{0.0, 90.0};
};

/// Whether the diagnosis uses a point: inside the model's domain (|slip angle| < 90 deg) and
/// inside the setup's "use" ranges.
[[nodiscard]] bool uses_point(const DiagnosisSetup& setup, const MeasuredPoint& point);

/// A test condition, the unit of the held-out groups: slip to 0.005, |slip angle| to 0.5 deg
/// (the repeat resolution of estimate_uncertainty), pass.
using Condition = std::tuple<long, long, int>;
[[nodiscard]] Condition condition_of(const MeasuredPoint& point);

/// Reads and validates a setup against the measured data (which decides which candidate
/// effects have their inputs; after the "use" filter it must leave at least one point and at
/// least two conditions to hold out); throws input::InputErrors listing every error.
[[nodiscard]] DiagnosisSetup read_setup(const input::Json& document, const std::string& file,
                                        const MeasuredData& data);
[[nodiscard]] DiagnosisSetup read_setup_file(const std::filesystem::path& path,
                                             const MeasuredData& data);

/// The free parameters a candidate effect brings, with their bounds (README of diagnose).
[[nodiscard]] std::vector<FreeParameter> effect_free_parameters(tm::EffectId id);
/// Switches an effect on in a model (with its default parameters unless already set).
void enable_effect(SingleWheelModel& model, tm::EffectId id);
/// Effect id from its name, or nullopt.
[[nodiscard]] std::optional<tm::EffectId> effect_from_name(std::string_view name);

}  // namespace roverlab::diagnose
