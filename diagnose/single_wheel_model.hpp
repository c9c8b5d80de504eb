// The quasi-static single-wheel model as a function of named parameters, for calibration and
// the sim-to-real diagnosis: set a soil key or an effect parameter by name, predict the
// measured channels at a measured point (its own load, slip, slip angle and pass).
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/json_fields.hpp"
#include "diagnose/measured_data.hpp"
#include "engine/terramechanics/effects.hpp"
#include "engine/terramechanics/quadrature.hpp"
#include "engine/terramechanics/soil.hpp"
#include "engine/terramechanics/wheel.hpp"

namespace roverlab::diagnose {

namespace tm = roverlab::terramechanics;

struct SingleWheelModel {
  tm::WheelGeometry wheel{};
  tm::SoilParameters soil{};
  tm::EffectSet effects{};
};

/// Names a model parameter accepts: every soil key of the study files (SI; *_deg in degrees)
/// and "<effect id>.<parameter>" for numeric effect parameters (e.g. "slip_sinkage.n1_drive").
[[nodiscard]] std::vector<std::string> model_parameter_keys();
/// Sets one parameter (throws std::invalid_argument naming the key if unknown).
void set_model_parameter(SingleWheelModel& model, std::string_view key, double value);
/// Reads one parameter (throws std::invalid_argument naming the key if unknown).
[[nodiscard]] double get_model_parameter(const SingleWheelModel& model, std::string_view key);
/// The valid range of a parameter and its unit, as the study files' readers check it
/// (studies/model_fields.hpp; degrees for *_deg keys). Throws std::invalid_argument if unknown.
[[nodiscard]] std::pair<input::Range, std::string> model_parameter_range(std::string_view key);

/// The model's value of each channel at a point (NaN where the model has no equilibrium).
struct Prediction {
  bool ok = false;
  std::array<double, 4> values{};  // indexed like Channel
};

/// Quasi-static prediction at the point's load, slip, slip angle and pass (passes 1..pass run
/// in sequence, with soil memory when the multipass effect is on).
[[nodiscard]] Prediction predict_point(const SingleWheelModel& model, const MeasuredPoint& point,
                                       const tm::GaussLegendreRule& rule);

}  // namespace roverlab::diagnose
