// --set /json/pointer=VALUE overrides, applied to the study document before it is parsed.
#pragma once

#include <string>
#include <vector>

#include "common/json_fields.hpp"

namespace roverlab::app {

/// Applies each "POINTER=VALUE" to `document`. VALUE is parsed as JSON when it is valid JSON
/// (numbers, true, arrays, objects, quoted strings), else taken as a plain string, unless it is
/// a number JSON cannot hold (1e999, nan, inf: an error). The pointer's parent must exist.
/// Errors (bad syntax, missing parent, such numbers) are collected into InputErrors that name
/// the --set argument and the pointer.
void apply_overrides(input::Json& document, const std::vector<std::string>& overrides);

}  // namespace roverlab::app
