// Readers and writers of the shared model inputs (see model_fields.hpp).
#include "studies/model_fields.hpp"

#include <algorithm>
#include <cmath>

#include "engine/terramechanics/builtin_soils.hpp"

namespace roverlab::studies {
namespace {

using input::describe_value;
using input::ErrorSink;
using input::FieldReader;
using input::FieldWriter;
using input::Json;

std::string builtin_soil_names() {
  std::string names;
  for (const auto& soil : tm::builtin_soils()) {
    names += (names.empty() ? "\"" : ", \"") + std::string(soil.name) + "\"";
  }
  return names;
}

const tm::BuiltinSoil* lookup_soil(const Json& name, const std::string& pointer, ErrorSink& sink) {
  const std::string expected = "the name of a built-in soil (" + builtin_soil_names() + ")";
  if (!name.is_string()) {
    sink.add(pointer, expected, describe_value(name));
    return nullptr;
  }
  const tm::BuiltinSoil* soil = tm::find_builtin_soil(name.get<std::string>());
  if (soil == nullptr) sink.add(pointer, expected, describe_value(name));
  return soil;
}

template <class Effect, class Fields>
void read_effect(FieldReader& effects, std::string_view id, Effect& effect, Fields fields) {
  const Json* member = effects.member(id);
  if (member == nullptr) return;
  effect.enabled = true;
  FieldReader reader(*member, effects.pointer(id), effects.sink());
  fields(reader, effect);
  reader.finish();
}

}  // namespace

SoilSpec read_soil(const Json& soil, const std::string& pointer, ErrorSink& sink,
                   const std::vector<std::string>& supplied_elsewhere) {
  SoilSpec spec;
  if (soil.is_string()) {
    if (const tm::BuiltinSoil* builtin = lookup_soil(soil, pointer, sink)) {
      spec.name = std::string(builtin->name);
      spec.parameters = builtin->parameters;
    }
    return spec;
  }
  FieldReader reader(soil, pointer, sink);
  if (!reader.is_object()) return spec;
  bool has_base = false;
  spec.name = "custom";
  if (const Json* base = reader.member("base")) {
    if (const tm::BuiltinSoil* builtin = lookup_soil(*base, reader.pointer("base"), sink)) {
      spec.parameters = builtin->parameters;
      spec.name = "custom on " + std::string(builtin->name);
      has_base = true;
    }
  }
  // Without a base the Bekker and shear parameters have no default.
  const bool lateral_given = reader.has("lateral_shear_modulus_m");
  soil_fields(reader, spec.parameters);
  if (!has_base && !reader.has("base")) {
    for (const char* key : {"n", "k_c", "k_phi", "friction_angle_deg", "shear_modulus_m"}) {
      const bool elsewhere = std::find(supplied_elsewhere.begin(), supplied_elsewhere.end(),
                                       key) != supplied_elsewhere.end();
      if (!reader.has(key) && !elsewhere) {
        sink.add(reader.pointer(key), "a value (required unless \"base\" names a built-in soil)",
                 "nothing");
      }
    }
  }
  if (!lateral_given && (!has_base || reader.has("shear_modulus_m"))) {
    spec.parameters.lateral_shear_modulus_m = spec.parameters.shear_modulus_m;  // documented default K_y = K_x
  }
  reader.finish();
  return spec;
}

tm::WheelGeometry read_wheel(const Json& wheel, const std::string& pointer, ErrorSink& sink) {
  tm::WheelGeometry geometry;
  FieldReader reader(wheel, pointer, sink);
  const Range size = Range::closed(kMinWheelSize_m, kMaxWheelSize_m);
  reader.number("radius_m", geometry.radius_m, size, "m", true);
  reader.number("width_m", geometry.width_m, size, "m", true);
  if (const Json* grousers = reader.member("grousers")) {
    FieldReader g(*grousers, reader.pointer("grousers"), sink);
    grouser_fields(g, geometry.grousers);
    g.finish();
  }
  reader.finish();
  return geometry;
}

tm::EffectSet read_effects(const Json& effects, const std::string& pointer,
                           const tm::SoilParameters& soil, ErrorSink& sink) {
  tm::EffectSet set;
  FieldReader reader(effects, pointer, sink);
  if (!reader.is_object()) return set;
  read_effect(reader, "grousers", set.grousers,
              [](auto& a, auto& e) { grouser_effect_fields(a, e); });
  read_effect(reader, "slip_sinkage", set.slip_sinkage,
              [](auto& a, auto& e) { slip_sinkage_fields(a, e); });
  read_effect(reader, "bulldozing", set.bulldozing,
              [](auto& a, auto& e) { bulldozing_fields(a, e); });
  read_effect(reader, "lateral", set.lateral, [](auto& a, auto& e) { lateral_fields(a, e); });
  read_effect(reader, "multipass", set.multipass,
              [](auto& a, auto& e) { multipass_fields(a, e); });

  // Parameters the soil can supply: the effect's own value wins, else the soil's, else error.
  set.rolling_resistance.coefficient = std::nan("");
  read_effect(reader, "rolling_resistance", set.rolling_resistance,
              [](auto& a, auto& e) { rolling_resistance_fields(a, e); });
  if (set.rolling_resistance.enabled && std::isnan(set.rolling_resistance.coefficient)) {
    set.rolling_resistance.coefficient = soil.rolling_resistance_coefficient;
    if (std::isnan(set.rolling_resistance.coefficient)) {
      sink.add(reader.pointer("rolling_resistance") + "/coefficient",
               "a coefficient >= 0 here or in the soil (rolling_resistance_coefficient)",
               "neither");
    }
  }
  if (!set.rolling_resistance.enabled) set.rolling_resistance.coefficient = 0.0;

  set.dynamic_contact.damping_Ns_m = std::nan("");
  read_effect(reader, "dynamic_contact", set.dynamic_contact,
              [](auto& a, auto& e) { dynamic_contact_fields(a, e); });
  if (set.dynamic_contact.enabled && std::isnan(set.dynamic_contact.damping_Ns_m)) {
    set.dynamic_contact.damping_Ns_m = soil.damping_Ns_m;
    if (std::isnan(set.dynamic_contact.damping_Ns_m)) {
      sink.add(reader.pointer("dynamic_contact") + "/damping_Ns_m",
               "a damping >= 0 [N s/m] here or in the soil (damping_Ns_m)", "neither");
    }
  }
  if (!set.dynamic_contact.enabled) set.dynamic_contact.damping_Ns_m = 0.0;
  reader.finish();  // unknown effect ids are reported with the list of valid ones
  return set;
}

void check_soil_with_wheel(const SoilSpec& soil, const tm::WheelGeometry& wheel,
                           const tm::EffectSet& effects, const std::string& soil_pointer,
                           const std::string& effects_pointer, ErrorSink& sink) {
  const tm::SoilParameters& p = soil.parameters;
  if (wheel.width_m > 0.0 && std::isfinite(p.k_c) && std::isfinite(p.k_phi)) {
    const double modulus = p.k_c / wheel.width_m + p.k_phi;
    if (!(modulus > 0.0)) {
      sink.add(soil_pointer + "/k_phi",
               "k_c/b + k_phi > 0 for the wheel width b = " + input::format_number(wheel.width_m) +
                   " m (docs/model.md §2)",
               "k_c/b + k_phi = " + input::format_number(modulus));
    }
  }
  if (p.a0 < p.a1 || p.a0 + p.a1 > 1.0) {
    sink.add(soil_pointer + "/a1",
             "a0 >= a1 and a0 + a1 <= 1, so that the stress peak lies inside the contact for "
             "every slip in [-1, 1]",
             "a0 = " + input::format_number(p.a0) + ", a1 = " + input::format_number(p.a1));
  }
  const bool needs_density = effects.bulldozing.enabled || grousers_act(wheel.grousers, effects);
  if (needs_density && std::isnan(p.density_kg_m3)) {
    sink.add(soil_pointer + "/density_kg_m3",
             "a density > 0 [kg/m^3] (the bulldozing and grouser effects need the soil weight)",
             "nothing");
  }
  // Grousers without height: a count with nothing standing on the rim is a forgotten height,
  // not a smooth wheel (count 0 is the smooth wheel).
  if (grousers_act(wheel.grousers, effects) && !(wheel.grousers.height_m > 0.0)) {
    sink.add(effects_pointer + "/grousers",
             "a grouser height > 0 (wheel grousers height_m) when the grousers effect is on and "
             "the wheel has grousers (count > 0; count 0 is a smooth wheel)",
             "count " + std::to_string(wheel.grousers.count) + ", height_m " +
                 input::format_number(wheel.grousers.height_m));
  }
}

bool grousers_act(const tm::Grousers& grousers, const tm::EffectSet& effects) {
  return effects.grousers.enabled && grousers.count > 0;
}

std::string grouser_effect_note(const tm::Grousers& grousers, const tm::EffectSet& effects) {
  if (!effects.grousers.enabled || grousers_act(grousers, effects)) return "";
  return "grousers effect on, but the wheel has no grousers (count 0): a smooth wheel, the "
         "effect contributes nothing";
}

void write_notes(const std::vector<std::string>& notes, Json& out) {
  if (!notes.empty()) out["notes"] = notes;
}

Json soil_json(const SoilSpec& soil) {
  Json out = Json::object();
  FieldWriter writer(out);
  soil_fields(writer, soil.parameters);
  return out;
}

Json wheel_json(const tm::WheelGeometry& wheel) {
  Json out = {{"radius_m", wheel.radius_m}, {"width_m", wheel.width_m}};
  Json grousers = Json::object();
  FieldWriter g(grousers);
  grouser_fields(g, wheel.grousers);
  out["grousers"] = grousers;
  return out;
}

Json effects_json(const tm::EffectSet& effects) {
  Json out = Json::object();
  auto write = [&](std::string_view id, const auto& effect, auto fields) {
    if (!effect.enabled) return;
    Json params = Json::object();
    FieldWriter writer(params);
    fields(writer, effect);
    out[std::string(id)] = params;
  };
  write("grousers", effects.grousers, [](auto& a, const auto& e) { grouser_effect_fields(a, e); });
  write("slip_sinkage", effects.slip_sinkage,
        [](auto& a, const auto& e) { slip_sinkage_fields(a, e); });
  write("bulldozing", effects.bulldozing, [](auto& a, const auto& e) { bulldozing_fields(a, e); });
  write("lateral", effects.lateral, [](auto& a, const auto& e) { lateral_fields(a, e); });
  write("multipass", effects.multipass, [](auto& a, const auto& e) { multipass_fields(a, e); });
  write("rolling_resistance", effects.rolling_resistance,
        [](auto& a, const auto& e) { rolling_resistance_fields(a, e); });
  write("dynamic_contact", effects.dynamic_contact,
        [](auto& a, const auto& e) { dynamic_contact_fields(a, e); });
  return out;
}

}  // namespace roverlab::studies
