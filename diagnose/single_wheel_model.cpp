// Named-parameter single-wheel model (see single_wheel_model.hpp). The soil and effect field
// lists of studies/model_fields.hpp are reused through two small archives, so the parameter
// names here are exactly the study-file keys.
#include "diagnose/single_wheel_model.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "engine/terramechanics/quasi_static.hpp"
#include "studies/model_fields.hpp"
#include "engine/terramechanics/units.hpp"

namespace roverlab::diagnose {
namespace {

using input::Range;

using terramechanics::kDegPerRad;

// Archive that lists the numeric keys of a field list.
struct KeyLister {
  std::string prefix;
  std::vector<std::string>* keys;
  void number(std::string_view key, const double&, const Range&, std::string_view, bool = false) {
    keys->push_back(prefix + std::string(key));
  }
  void angle_deg(std::string_view key, const double&, const Range&, bool = false) {
    keys->push_back(prefix + std::string(key));
  }
  void integer(std::string_view, const int&, int, int, bool = false) {}
  void boolean(std::string_view, const bool&, bool = false) {}
  template <class E, class O>
  void choice(std::string_view, const E&, O, bool = false) {}
};

// Archive that reads (get) or writes (set) the numeric field named `key`.
template <bool kSet>
struct FieldAccess {
  std::string_view key;
  double value = 0.0;
  bool found = false;
  void number(std::string_view k, std::conditional_t<kSet, double&, const double&> field,
              const Range&, std::string_view, bool = false) {
    if (k != key) return;
    found = true;
    if constexpr (kSet) field = value; else value = field;
  }
  void angle_deg(std::string_view k, std::conditional_t<kSet, double&, const double&> field,
                 const Range&, bool = false) {
    if (k != key) return;
    found = true;
    if constexpr (kSet) field = value / kDegPerRad; else value = field * kDegPerRad;
  }
  template <class I>
  void integer(std::string_view, I&, int, int, bool = false) {}
  template <class B>
  void boolean(std::string_view, B&, bool = false) {}
  template <class E, class O>
  void choice(std::string_view, E&, O, bool = false) {}
};

// Archive that finds the range and unit of the numeric field named `key`.
struct RangeFinder {
  std::string_view key;
  Range range{};
  std::string unit;
  bool found = false;
  void number(std::string_view k, const double&, const Range& r, std::string_view u,
              bool = false) {
    if (k != key) return;
    found = true;
    range = r;
    unit = std::string(u);
  }
  void angle_deg(std::string_view k, const double&, const Range& r, bool = false) {
    if (k != key) return;
    found = true;
    range = r;
    unit = "deg";
  }
  void integer(std::string_view, const int&, int, int, bool = false) {}
  void boolean(std::string_view, const bool&, bool = false) {}
  template <class E, class O>
  void choice(std::string_view, const E&, O, bool = false) {}
};

// Applies `visit(archive, effect_fields...)` for the effect named by the key prefix.
template <class Archive, class Effects>
bool visit_effect(std::string_view id, Archive& a, Effects& e) {
  using namespace studies;
  if (id == "grousers") grouser_effect_fields(a, e.grousers);
  else if (id == "slip_sinkage") slip_sinkage_fields(a, e.slip_sinkage);
  else if (id == "bulldozing") bulldozing_fields(a, e.bulldozing);
  else if (id == "multipass") multipass_fields(a, e.multipass);
  else if (id == "rolling_resistance") rolling_resistance_fields(a, e.rolling_resistance);
  else if (id == "dynamic_contact") dynamic_contact_fields(a, e.dynamic_contact);
  else return false;
  return true;
}

template <bool kSet, class Model>
double access(Model& model, std::string_view key, double value) {
  const auto dot = key.find('.');
  FieldAccess<kSet> archive{dot == std::string_view::npos ? key : key.substr(dot + 1), value};
  if (dot == std::string_view::npos) {
    studies::soil_fields(archive, model.soil);
  } else {
    visit_effect(key.substr(0, dot), archive, model.effects);
  }
  if (!archive.found) {
    std::string valid;
    for (const std::string& k : model_parameter_keys()) valid += (valid.empty() ? "" : ", ") + k;
    throw std::invalid_argument("unknown model parameter \"" + std::string(key) +
                                "\"; valid: " + valid);
  }
  return archive.value;
}

}  // namespace

std::vector<std::string> model_parameter_keys() {
  std::vector<std::string> keys;
  const tm::SoilParameters soil{};
  KeyLister soil_lister{"", &keys};
  studies::soil_fields(soil_lister, soil);
  const tm::EffectSet effects{};
  for (const auto id : tm::kAllEffectIds) {
    KeyLister lister{std::string(tm::to_string(id)) + ".", &keys};
    visit_effect(tm::to_string(id), lister, effects);
  }
  return keys;
}

std::pair<Range, std::string> model_parameter_range(std::string_view key) {
  const auto dot = key.find('.');
  RangeFinder finder{dot == std::string_view::npos ? key : key.substr(dot + 1)};
  const tm::SoilParameters soil{};
  const tm::EffectSet effects{};
  if (dot == std::string_view::npos) {
    studies::soil_fields(finder, soil);
  } else {
    visit_effect(key.substr(0, dot), finder, effects);
  }
  if (!finder.found) {
    throw std::invalid_argument("unknown model parameter \"" + std::string(key) + "\"");
  }
  return {finder.range, finder.unit};
}

void set_model_parameter(SingleWheelModel& model, std::string_view key, double value) {
  access<true>(model, key, value);
}

double get_model_parameter(const SingleWheelModel& model, std::string_view key) {
  return access<false>(model, key, 0.0);
}

Prediction predict_point(const SingleWheelModel& model, const MeasuredPoint& point,
                         const tm::GaussLegendreRule& rule) {
  Prediction prediction;
  // The model's domain ends short of pure side slip (tan beta): no prediction at |beta| >= 90.
  constexpr double kMaxSlipAngle_deg = 90.0;
  if (std::abs(point.slip_angle_deg) >= kMaxSlipAngle_deg) return prediction;
  const double beta = point.slip_angle_deg / kDegPerRad;
  tm::SoilMemory memory{};
  tm::QuasiStaticResult result{};
  for (int pass = 1; pass <= point.pass; ++pass) {
    if (pass > 1 && model.effects.multipass.enabled) {
      memory = tm::memory_after_pass(memory, result.sinkage_m, model.effects.multipass);
    }
    result = tm::solve_quasi_static(model.wheel, model.soil, model.effects, point.slip, beta,
                                    point.vertical_load_N, memory, rule);
    if (result.status != tm::QuasiStaticStatus::ok) return prediction;
  }
  prediction.values[static_cast<std::size_t>(Channel::drawbar_pull_N)] = result.forces.drawbar_pull_N;
  prediction.values[static_cast<std::size_t>(Channel::torque_Nm)] = result.forces.resisting_torque_Nm;
  // Sinkage as a carriage potentiometer measures it: below the virgin surface (rut + pass).
  prediction.values[static_cast<std::size_t>(Channel::sinkage_m)] = memory.rut_depth_m + result.sinkage_m;
  prediction.values[static_cast<std::size_t>(Channel::lateral_force_N)] = result.forces.lateral_force_N;
  prediction.ok = std::isfinite(result.forces.drawbar_pull_N) && std::isfinite(result.sinkage_m);
  return prediction;
}

}  // namespace roverlab::diagnose
