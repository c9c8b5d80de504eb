// Diagnosis setup reader (see setup.hpp).
#include "diagnose/setup.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "studies/study.hpp"

namespace roverlab::diagnose {
namespace {

using input::ErrorSink;
using input::FieldReader;
using input::Json;

// Default number of held-out groups of conditions.
constexpr int kDefaultFolds = 6;
constexpr int kMaxFolds = 50;
// Stated uncertainty of a channel, in its unit (N, N m, m): 1e-9 to 1e9. A residual is divided
// by it and squared; below 1e-9 a 1 N or 1 mm residual already gives (1e9)^2 and an uncertainty
// of 5e-324 overflows the gap to infinity; above 1e9 no residual registers.
constexpr double kMinStatedUncertainty = 1.0e-9;
constexpr double kMaxStatedUncertainty = 1.0e9;
// Grouping resolution of conditions (held-out groups): as estimate_uncertainty's repeats.
constexpr double kSlipConditionResolution = 0.005;
constexpr double kSlipAngleConditionResolution_deg = 0.5;
// The model's domain ends short of pure side slip (single_wheel_model.cpp predict_point).
constexpr double kMaxSlipAngle_deg = 90.0;

std::string effect_names() {
  std::string names;
  for (const auto id : tm::kAllEffectIds) {
    names += (names.empty() ? "\"" : ", \"") + std::string(tm::to_string(id)) + "\"";
  }
  return names;
}

std::vector<tm::EffectId> read_effect_list(FieldReader& reader, std::string_view key,
                                           ErrorSink& sink, bool& present) {
  std::vector<tm::EffectId> ids;
  const Json* list = reader.member(key);
  present = list != nullptr;
  if (list == nullptr) return ids;
  const std::string pointer = reader.pointer(key);
  if (!list->is_array()) {
    sink.add(pointer, "an array of effect ids (" + effect_names() + ")", input::describe_value(*list));
    return ids;
  }
  for (std::size_t i = 0; i < list->size(); ++i) {
    const Json& item = (*list)[i];
    const auto id = item.is_string() ? effect_from_name(item.get<std::string>()) : std::nullopt;
    if (!id) {
      sink.add(pointer + "/" + std::to_string(i), "an effect id (" + effect_names() + ")",
               input::describe_value(item));
      continue;
    }
    if (std::find(ids.begin(), ids.end(), *id) != ids.end()) {
      sink.add(pointer + "/" + std::to_string(i), "each effect at most once",
               "a second \"" + item.get<std::string>() + "\"");
      continue;
    }
    ids.push_back(*id);
  }
  return ids;
}

// Why a candidate cannot be diagnosed from these data/this wheel, or "" if it can.
std::string missing_inputs(tm::EffectId id, const SingleWheelModel& model, const MeasuredData& data) {
  bool multi_pass = false, slip_angle = false;
  for (const auto& p : data.points) {
    multi_pass = multi_pass || p.pass > 1;
    slip_angle = slip_angle || (p.slip_angle_deg != 0.0 && std::abs(p.slip_angle_deg) < 90.0);
  }
  switch (id) {
    case tm::EffectId::grousers:
      return model.wheel.grousers.count > 0 && model.wheel.grousers.height_m > 0.0
                 ? "" : "the wheel has no grousers";
    case tm::EffectId::multipass: return multi_pass ? "" : "every point is pass 1";
    case tm::EffectId::lateral: return slip_angle ? "" : "no point has a slip angle";
    case tm::EffectId::dynamic_contact:
      return "it acts only in dynamic simulation (the diagnosis is quasi-static)";
    case tm::EffectId::bulldozing:
      return std::isnan(model.soil.density_kg_m3) ? "the soil has no density_kg_m3" : "";
    default: return "";
  }
}

// The "use" filter must leave points, and the points at least two conditions (one is held out
// at a time). Errors name the filter, or the measured file with its rows.
void check_point_selection(const DiagnosisSetup& setup, const MeasuredData& data,
                           bool use_given, ErrorSink& sink, ErrorSink& data_sink) {
  std::size_t in_domain = 0, slip_kept = 0, angle_kept = 0;
  std::set<Condition> conditions;
  const MeasuredPoint* example = nullptr;
  for (const MeasuredPoint& p : data.points) {
    if (!(std::abs(p.slip_angle_deg) < kMaxSlipAngle_deg)) continue;
    ++in_domain;
    const double beta = std::abs(p.slip_angle_deg);
    slip_kept += p.slip >= setup.slip_range.first && p.slip <= setup.slip_range.second;
    angle_kept += beta >= setup.slip_angle_range_deg.first && beta <= setup.slip_angle_range_deg.second;
    if (uses_point(setup, p)) {
      conditions.insert(condition_of(p));
      example = &p;
    }
  }
  if (in_domain == 0) {
    data_sink.add("", "at least one row with |slip angle| < 90 deg (the model's domain)",
                  "none of its " + std::to_string(data.points.size()) + " rows");
    return;
  }
  if (example == nullptr) {
    const char* filter = slip_kept == 0 ? "/use/slip" : (angle_kept == 0 ? "/use/slip_angle_deg" : "/use");
    sink.add(filter,
             std::string("a \"use\" filter that keeps at least one row of ") + data.file,
             "a filter that excluded every one of its " + std::to_string(in_domain) +
                 " rows with |slip angle| < 90 deg (slip kept by /use/slip: " +
                 std::to_string(slip_kept) + " rows, slip angle kept by /use/slip_angle_deg: " +
                 std::to_string(angle_kept) + " rows)");
    return;
  }
  if (conditions.size() < 2) {
    data_sink.add("line " + std::to_string(example->line),
                  "rows at two or more test conditions (slip to 0.005, slip angle to 0.5 deg, "
                  "pass) among those the diagnosis uses, so that whole conditions can be held out",
                  "every used row at one condition (slip " + input::format_number(example->slip) +
                      ", slip angle " + input::format_number(example->slip_angle_deg) +
                      " deg, pass " + std::to_string(example->pass) + ")" +
                      (use_given ? " after the setup's \"use\" filter" : ""));
  }
}

}  // namespace

bool uses_point(const DiagnosisSetup& setup, const MeasuredPoint& p) {
  const double beta = std::abs(p.slip_angle_deg);
  return beta < kMaxSlipAngle_deg && p.slip >= setup.slip_range.first &&
         p.slip <= setup.slip_range.second && beta >= setup.slip_angle_range_deg.first &&
         beta <= setup.slip_angle_range_deg.second;
}

Condition condition_of(const MeasuredPoint& p) {
  return {std::lround(p.slip / kSlipConditionResolution),
          std::lround(std::abs(p.slip_angle_deg) / kSlipAngleConditionResolution_deg), p.pass};
}

std::optional<tm::EffectId> effect_from_name(std::string_view name) {
  for (const auto id : tm::kAllEffectIds) {
    if (tm::to_string(id) == name) return id;
  }
  return std::nullopt;
}

std::vector<FreeParameter> effect_free_parameters(tm::EffectId id) {
  switch (id) {
    case tm::EffectId::grousers:
      return {{"grousers.shear_radius_factor", 0.0, 1.0}, {"grousers.passive_thrust_factor", 0.0, 3.0}};
    case tm::EffectId::slip_sinkage:
      return {{"slip_sinkage.n1_drive", 0.0, 2.0}, {"slip_sinkage.n1_skid", 0.0, 2.0}};
    case tm::EffectId::bulldozing: return {{"bulldozing.coefficient", 0.0, 5.0}};
    case tm::EffectId::lateral: return {{"lateral_shear_modulus_m", 0.0005, 0.1}};
    case tm::EffectId::multipass:
      return {{"multipass.reload_stiffness_ratio", 1.0, 100.0}, {"multipass.rut_retention", 0.0, 1.0}};
    case tm::EffectId::rolling_resistance: return {{"rolling_resistance.coefficient", 0.0, 0.3}};
    case tm::EffectId::dynamic_contact: return {};
  }
  return {};
}

void enable_effect(SingleWheelModel& model, tm::EffectId id) {
  tm::EffectSet& e = model.effects;
  e.set_enabled(id, true);
  if (id == tm::EffectId::rolling_resistance && e.rolling_resistance.coefficient == 0.0) {
    // Start value when the soil gives none: the paper's Table 4 correction.
    constexpr double kTable4RollingResistance = 0.05;
    e.rolling_resistance.coefficient = std::isfinite(model.soil.rolling_resistance_coefficient)
                                           ? model.soil.rolling_resistance_coefficient
                                           : kTable4RollingResistance;
  }
}

DiagnosisSetup read_setup(const Json& document, const std::string& file, const MeasuredData& data) {
  ErrorSink sink(file);
  DiagnosisSetup setup;
  setup.file = file;
  FieldReader reader(document, "", sink);
  if (const Json* wheel = reader.member("wheel")) {
    setup.model.wheel = studies::read_wheel(*wheel, "/wheel", sink);
  } else {
    sink.add("/wheel", "a wheel object {radius_m, width_m, grousers}", "nothing (required)");
  }
  // Calibration bounds: soil keys with [lo, hi], lo < hi, both inside the key's valid range
  // (the soil readers' ranges). Absent or {}: a fixed baseline, nothing calibrated.
  const std::vector<std::string> keys = model_parameter_keys();
  if (const Json* calibrate = reader.member("calibrate")) {
    if (!calibrate->is_object()) {
      sink.add("/calibrate", "an object of soil keys with [lower, upper] bounds",
               input::describe_value(*calibrate));
    } else {
      for (const auto& [key, bounds] : calibrate->items()) {
        const std::string pointer = "/calibrate/" + input::escape_pointer_token(key);
        const bool soil_key = key.find('.') == std::string::npos &&
                              std::find(keys.begin(), keys.end(), key) != keys.end();
        if (!soil_key) {
          std::string valid;
          for (const auto& k : keys) {
            if (k.find('.') == std::string::npos) valid += (valid.empty() ? "" : ", ") + k;
          }
          sink.add(pointer, "a soil key (" + valid + ")", "the unknown key \"" + key + "\"");
          continue;
        }
        if (!bounds.is_array() || bounds.size() != 2 || !bounds[0].is_number() ||
            !bounds[1].is_number()) {
          sink.add(pointer, "[lower, upper], two numbers", input::describe_value(bounds));
          continue;
        }
        const double lo = bounds[0].get<double>(), hi = bounds[1].get<double>();
        if (!(lo < hi)) {
          sink.add(pointer, "a non-empty interval (lower < upper)", input::describe_value(bounds));
          continue;
        }
        const auto [range, unit] = model_parameter_range(key);
        bool inside = true;
        for (const auto& [index, value] : {std::pair{0, lo}, std::pair{1, hi}}) {
          if (!range.contains(value)) {
            sink.add(pointer + "/" + std::to_string(index),
                     (index == 0 ? "a lower bound: " : "an upper bound: ") + range.describe(unit) +
                         " (the valid range of " + key + ")",
                     input::format_number(value));
            inside = false;
          }
        }
        if (inside) setup.calibrate.push_back({key, lo, hi});
      }
    }
  }
  std::vector<std::string> calibrated_keys;
  for (const FreeParameter& p : setup.calibrate) calibrated_keys.push_back(p.key);

  studies::SoilSpec soil;
  if (const Json* s = reader.member("soil")) {
    soil = studies::read_soil(*s, "/soil", sink, calibrated_keys);
  } else {
    sink.add("/soil", "a soil object or the name of a built-in soil", "nothing (required)");
  }
  // A calibrated key the soil leaves unset starts at the middle of its bounds (README).
  for (FreeParameter& p : setup.calibrate) {
    if (!std::isnan(get_model_parameter(SingleWheelModel{{}, soil.parameters, {}}, p.key))) continue;
    p.initial = 0.5 * (p.lower + p.upper);
    SingleWheelModel start{{}, soil.parameters, {}};
    set_model_parameter(start, p.key, p.initial);
    soil.parameters = start.soil;
    if (p.key == "shear_modulus_m" && std::isnan(soil.parameters.lateral_shear_modulus_m)) {
      soil.parameters.lateral_shear_modulus_m = p.initial;  // K_y = K_x, as the soil reader does
    }
  }
  setup.model.soil = soil.parameters;
  setup.soil_name = soil.name;

  bool baseline_present = false, candidates_present = false;
  setup.baseline_effects = read_effect_list(reader, "baseline_effects", sink, baseline_present);
  std::vector<tm::EffectId> candidates =
      read_effect_list(reader, "candidate_effects", sink, candidates_present);

  // Start values of effect parameters (any effect).
  if (const Json* params = reader.member("effect_parameters")) {
    setup.model.effects = studies::read_effects(*params, "/effect_parameters", setup.model.soil, sink);
    // Parsing switched them on; only the baseline's stay on.
    for (const auto id : tm::kAllEffectIds) setup.model.effects.set_enabled(id, false);
  }
  for (const auto id : setup.baseline_effects) enable_effect(setup.model, id);

  if (const Json* u = reader.member("uncertainty")) {
    FieldReader ur(*u, "/uncertainty", sink);
    for (const Channel c : kAllChannels) {
      double sigma = std::nan("");
      ur.number(to_string(c), sigma,
                input::Range::closed(kMinStatedUncertainty, kMaxStatedUncertainty),
                c == Channel::sinkage_m ? "m" : (c == Channel::torque_Nm ? "N m" : "N"));
      if (std::isfinite(sigma)) setup.stated_uncertainty[channel_index(c)] = sigma;
    }
    ur.finish();
  }
  reader.integer("folds", setup.folds, 2, kMaxFolds);
  if (const Json* use = reader.member("use")) {
    FieldReader ur(*use, "/use", sink);
    auto range = [&](std::string_view key, std::pair<double, double>& out, double lo, double hi) {
      const Json* r = ur.member(key);
      if (r == nullptr) return;
      const std::string expected = "[lower, upper] within [" + input::format_number(lo) + ", " +
                                   input::format_number(hi) + "], lower <= upper";
      if (!r->is_array() || r->size() != 2 || !(*r)[0].is_number() || !(*r)[1].is_number() ||
          (*r)[0].get<double>() > (*r)[1].get<double>() || (*r)[0].get<double>() < lo ||
          (*r)[1].get<double>() > hi) {
        sink.add(ur.pointer(key), expected, input::describe_value(*r));
        return;
      }
      out = {(*r)[0].get<double>(), (*r)[1].get<double>()};
    };
    range("slip", setup.slip_range, -1.0, 1.0);
    range("slip_angle_deg", setup.slip_angle_range_deg, 0.0, 90.0);
    ur.finish();
  }
  reader.finish();
  ErrorSink data_sink(data.file);
  if (sink.empty()) check_point_selection(setup, data, reader.has("use"), sink, data_sink);

  // Candidates: as given (each must have its inputs), or every effect not in the baseline
  // whose inputs exist.
  if (candidates_present) {
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      const auto id = candidates[i];
      const std::string why = missing_inputs(id, setup.model, data);
      const std::string pointer = "/candidate_effects/" + std::to_string(i);
      std::string quoted = "\"";
      quoted.append(tm::to_string(id)).append("\"");
      if (std::find(setup.baseline_effects.begin(), setup.baseline_effects.end(), id) !=
          setup.baseline_effects.end()) {
        sink.add(pointer, "an effect that is not in baseline_effects", quoted);
      } else if (!why.empty()) {
        sink.add(pointer, "an effect whose inputs exist", quoted.append(": ").append(why));
      } else {
        setup.candidate_effects.push_back(id);
      }
    }
  } else {
    for (const auto id : tm::kAllEffectIds) {
      if (std::find(setup.baseline_effects.begin(), setup.baseline_effects.end(), id) !=
          setup.baseline_effects.end()) {
        continue;
      }
      const std::string why = missing_inputs(id, setup.model, data);
      if (why.empty()) {
        setup.candidate_effects.push_back(id);
      } else {
        setup.excluded_candidates.push_back(std::string(tm::to_string(id)) + ": " + why);
      }
    }
  }
  if (sink.empty()) {
    studies::check_soil_with_wheel(soil, setup.model.wheel, setup.model.effects, "/soil",
                                   "/baseline_effects", sink);
  }
  std::vector<input::InputError> errors = sink.errors();
  errors.insert(errors.end(), data_sink.errors().begin(), data_sink.errors().end());
  if (!errors.empty()) throw input::InputErrors(std::move(errors));
  return setup;
}

DiagnosisSetup read_setup_file(const std::filesystem::path& path, const MeasuredData& data) {
  const auto source = studies::read_study_file(path);
  return read_setup(input::parse_json_text(source.text, source.path), source.path, data);
}

}  // namespace roverlab::diagnose
