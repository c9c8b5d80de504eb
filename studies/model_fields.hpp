// The field lists of the model inputs shared by every study type: soil, wheel, effects, and
// the quadrature setting. Each list is written once as a template over an archive
// (common/json_fields.hpp): FieldReader reads and validates it, FieldWriter writes the resolved
// spec, so the keys, units and ranges cannot drift apart.
#pragma once

#include <string>
#include <vector>

#include "common/json_fields.hpp"
#include "engine/terramechanics/constants.hpp"
#include "engine/terramechanics/effects.hpp"
#include "engine/terramechanics/quadrature.hpp"
#include "engine/terramechanics/soil.hpp"
#include "engine/terramechanics/wheel.hpp"

namespace roverlab::studies {

namespace tm = roverlab::terramechanics;
using input::Range;

/// Rim radius and rim width of a wheel [m]: 1 cm to 5 m. Testbed and rover wheels are 5–50 cm
/// (MER 13 cm, ExoMars 14 cm, the CMU wheel 6 cm); the wheel–soil law's quadrature and the
/// quasi-static solver's bracket (r/1024 upward) need a radius far from underflow, and a
/// radius of 1e-9 m gives NaN forces.
inline constexpr double kMinWheelSize_m = 0.01;
inline constexpr double kMaxWheelSize_m = 5.0;

/// Largest |k_c| and |k_phi| in SI (N/m^(n+1), N/m^(n+2)): 1e10, a thousand times the stiffest
/// built-in soil (their |k| span 1e2–1e7). Either may be negative (only k_c/b + k_phi > 0 is
/// required); the bound keeps calibration intervals and the optimiser's scaling finite.
inline constexpr double kMaxBekkerModulus = 1.0e10;

/// A soil as the user named it: a built-in set, or parameters (optionally on a built-in base).
struct SoilSpec {
  /// Built-in name, "custom", or "custom on <base>".
  std::string name;
  tm::SoilParameters parameters{};
};

/// Numerical settings of the wheel–soil law.
struct ModelSettings {
  /// Gauss–Legendre nodes per contact region [-], in [2, 64].
  int nodes_per_region = tm::kDefaultNodesPerRegion;
};

template <class Archive, class Soil>
void soil_fields(Archive& a, Soil& s) {
  a.number("n", s.n, Range::positive(), "-");
  a.number("k_c", s.k_c, Range::closed(-kMaxBekkerModulus, kMaxBekkerModulus), "N/m^(n+1)");
  a.number("k_phi", s.k_phi, Range::closed(-kMaxBekkerModulus, kMaxBekkerModulus), "N/m^(n+2)");
  a.number("cohesion_Pa", s.cohesion_Pa, Range::non_negative(), "Pa");
  a.angle_deg("friction_angle_deg", s.friction_angle_rad, Range::open(0.0, 90.0));
  a.number("shear_modulus_m", s.shear_modulus_m, Range::positive(), "m");
  a.number("lateral_shear_modulus_m", s.lateral_shear_modulus_m, Range::positive(), "m");
  a.number("density_kg_m3", s.density_kg_m3, Range::positive(), "kg/m^3");
  a.number("a0", s.a0, Range::closed(0.0, 1.0), "-");
  a.number("a1", s.a1, Range::closed(0.0, 1.0), "-");
  a.number("rebound_ratio", s.rebound_ratio, Range::half_open(0.0, 1.0), "-");
  a.number("adhesion_limit", s.adhesion_limit, Range::positive(), "-");
  a.number("shear_offset_m", s.shear_offset_m, Range::non_negative(), "m");
  a.number("rolling_resistance_coefficient", s.rolling_resistance_coefficient,
           Range::non_negative(), "-");
  a.number("compaction_capability", s.compaction_capability, Range::non_negative(), "-");
  a.number("stiffness_N_m3", s.stiffness_N_m3, Range::positive(), "N/m^3");
  a.number("damping_Ns_m", s.damping_Ns_m, Range::non_negative(), "N s/m");
}

template <class Archive, class Grousers>
void grouser_fields(Archive& a, Grousers& g) {
  a.integer("count", g.count, 0, terramechanics::kMaxGrouserCount);
  a.number("height_m", g.height_m, Range::closed(0.0, terramechanics::kMaxGrouserHeight_m), "m");
  a.number("tread_ratio", g.tread_ratio, Range::closed(0.0, 1.0), "-");
}

template <class Archive, class Effect>
void grouser_effect_fields(Archive& a, Effect& e) {
  a.number("shear_radius_factor", e.shear_radius_factor, Range::closed(0.0, 1.0), "-");
  a.number("passive_thrust_factor", e.passive_thrust_factor, Range::non_negative(), "-");
}
template <class Archive, class Effect>
void slip_sinkage_fields(Archive& a, Effect& e) {
  a.number("n1_drive", e.n1_drive, Range::non_negative(), "-");
  a.number("n1_skid", e.n1_skid, Range::non_negative(), "-");
}
template <class Archive, class Effect>
void bulldozing_fields(Archive& a, Effect& e) {
  a.number("coefficient", e.coefficient, Range::non_negative(), "-");
  a.boolean("front", e.front);
  a.boolean("side_wall", e.side_wall);
}
template <class Archive, class Effect>
void lateral_fields(Archive& a, Effect& e) {
  a.choice("coupling", e.coupling,
           {{"coupled", tm::LateralCoupling::coupled},
            {"independent", tm::LateralCoupling::independent}});
}
template <class Archive, class Effect>
void multipass_fields(Archive& a, Effect& e) {
  a.number("reload_stiffness_ratio", e.reload_stiffness_ratio,
           Range{1.0, std::numeric_limits<double>::infinity(), true, true}, "-");
  a.number("rut_retention", e.rut_retention, Range::closed(0.0, 1.0), "-");
}
template <class Archive, class Effect>
void rolling_resistance_fields(Archive& a, Effect& e) {
  a.number("coefficient", e.coefficient, Range::non_negative(), "-");
}
template <class Archive, class Effect>
void dynamic_contact_fields(Archive& a, Effect& e) {
  a.number("damping_Ns_m", e.damping_Ns_m, Range::non_negative(), "N s/m");
}

template <class Archive, class Settings>
void model_settings_fields(Archive& a, Settings& m) {
  a.integer("nodes_per_region", m.nodes_per_region, 2, tm::GaussLegendreRule::kMaxNodes);
}

/// Reads `soil` (a built-in name or an object, optionally with "base") at `pointer`. Without a
/// base, n, k_c, k_phi, friction_angle_deg and shear_modulus_m are required, except the keys in
/// `supplied_elsewhere` (a diagnosis setup calibrates them from their bounds).
SoilSpec read_soil(const input::Json& soil, const std::string& pointer, input::ErrorSink& sink,
                   const std::vector<std::string>& supplied_elsewhere = {});
/// Reads the wheel object (radius_m, width_m, grousers).
tm::WheelGeometry read_wheel(const input::Json& wheel, const std::string& pointer,
                             input::ErrorSink& sink);
/// Reads the "effects" object: keys are effect ids, values objects of that effect's parameters
/// ({} for the defaults). Parameters the soil can supply (rolling-resistance coefficient,
/// damping) are filled from it when absent; missing ones are errors.
tm::EffectSet read_effects(const input::Json& effects, const std::string& pointer,
                           const tm::SoilParameters& soil, input::ErrorSink& sink);
/// Cross-checks of soil and wheel together (k_c/b + k_phi > 0, density where an effect needs
/// it, a grouser height when the grouser effect is on and the wheel has grousers). A wheel
/// without grousers (count 0) under the grouser effect is no error: it is a smooth wheel, the
/// effect contributes nothing (engine/terramechanics/wheel_soil.cpp [E1]), and
/// grouser_effect_notes says so.
void check_soil_with_wheel(const SoilSpec& soil, const tm::WheelGeometry& wheel,
                           const tm::EffectSet& effects, const std::string& soil_pointer,
                           const std::string& effects_pointer, input::ErrorSink& sink);

/// Whether the grouser effect acts on a wheel with these grousers (count > 0).
[[nodiscard]] bool grousers_act(const tm::Grousers& grousers, const tm::EffectSet& effects);
/// The note of a valid input that does less than it may suggest: the grouser effect on a wheel
/// without grousers (count 0). Empty when the effect is off or acts.
[[nodiscard]] std::string grouser_effect_note(const tm::Grousers& grousers,
                                              const tm::EffectSet& effects);
/// Writes `notes` as the resolved JSON's "notes" (an array of strings; the channel for remarks
/// on a valid study, which carry no status), and nothing when there are none.
void write_notes(const std::vector<std::string>& notes, input::Json& out);

/// Resolved JSON of each part (SI; angles in degrees for *_deg keys).
input::Json soil_json(const SoilSpec& soil);
input::Json wheel_json(const tm::WheelGeometry& wheel);
input::Json effects_json(const tm::EffectSet& effects);

}  // namespace roverlab::studies
