// Built-in soil sets (docs/model.md §6): the RCAST paper's Tables 2-4, the CMU testbed sand from
// its plate tests, the ESA ES-3 sand (assumed analogue set) and classic literature sets.
//
// Every value is SI, converted from the source's units through units.hpp. Each set carries its
// full source reference and says which values the source does not give (assumed). The table
// with literature and SI values side by side is engine/terramechanics/SOILS.md.
#pragma once

#include <span>
#include <string_view>

#include "engine/terramechanics/soil.hpp"

namespace roverlab::terramechanics {

/// One built-in soil: an identifier usable in input files (lower-case snake case), a one-line
/// description, the full source reference (including what was assumed or not verified) and the
/// SI parameters.
struct BuiltinSoil {
  std::string_view name;
  std::string_view description;
  std::string_view source;
  SoilParameters parameters;
};

/// All built-in soils, in a stable order (paper tables first, then measured testbed sands,
/// then literature sets). The storage lives for the whole program; the span never dangles.
std::span<const BuiltinSoil> builtin_soils();

/// The built-in soil with exactly this name (case-sensitive), or nullptr if there is none.
const BuiltinSoil* find_builtin_soil(std::string_view name);

}  // namespace roverlab::terramechanics
