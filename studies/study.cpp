// Study dispatch by the "study" key, file reading, and the built-in default study.
#include "studies/study.hpp"

#include <fstream>
#include <sstream>

#include "studies/rover/rover_studies.hpp"
#include "studies/single_wheel/single_wheel.hpp"

namespace roverlab::studies {
namespace {

using input::ErrorSink;
using input::Json;

// The built-in default study: the single-wheel testbed of the RCAST paper §3.3 on the Table 4
// soil with the 18-grouser wheel (identical to studies/examples/single_wheel_table4.json; a
// test keeps the two equal).
constexpr const char* kDefaultStudy = R"json({
  "study": "single_wheel",
  "description": "RCAST paper §3.3: 18-grouser wheel on the tuned MIT dry sand (Table 4), the 7 slips of §3.3, quasi-static. Wheel size and load are not given in the paper: r = 0.10 m, b = 0.06 m, 10 mm grousers and 50 N are assumed.",
  "wheel": {"radius_m": 0.10, "width_m": 0.06,
            "grousers": {"count": 18, "height_m": 0.010, "tread_ratio": 0.1}},
  "soil": "mit_dry_sand_tuned",
  "vertical_load_N": 50.0,
  "slips": [0.04, 0.15, 0.24, 0.35, 0.46, 0.57, 0.66],
  "slip_angle_deg": 0.0,
  "passes": 1,
  "mode": "quasi_static",
  "effects": {"grousers": {}, "rolling_resistance": {}}
}
)json";

}  // namespace

std::vector<std::string> study_types() {
  return {"single_wheel", "slope_climb", "max_slope", "obstacle", "traverse", "point_turn", "cross_hill"};
}

std::unique_ptr<Study> parse_study(const Json& document, const std::string& file) {
  ErrorSink sink(file);
  std::string expected = "one of the study types";
  for (const std::string& type : study_types()) expected += " \"" + type + "\"";
  if (!document.is_object()) {
    sink.add("", "a JSON object with a \"study\" key", input::describe_value(document));
    sink.throw_if_any();
  }
  const auto it = document.find("study");
  if (it == document.end()) {
    sink.add("/study", expected, "nothing (the key is required)");
    sink.throw_if_any();
  }
  if (it->is_string() && it->get<std::string>() == "single_wheel") {
    return parse_single_wheel(document, file);
  }
  for (const RoverStudyKind kind : kRoverStudyKinds) {
    if (it->is_string() && it->get<std::string>() == to_string(kind)) {
      return parse_rover_study(kind, document, file);
    }
  }
  sink.add("/study", expected, input::describe_value(*it));
  sink.throw_if_any();
  return nullptr;
}

StudySource read_study_file(const std::filesystem::path& path) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) {
    ErrorSink sink(path.string());
    sink.add("", "a readable JSON study file", "a directory");
    sink.throw_if_any();
  }
  std::ifstream stream(path, std::ios::binary);
  if (!stream) {
    ErrorSink sink(path.string());
    sink.add("", "a readable JSON study file", "a file that cannot be opened");
    sink.throw_if_any();
  }
  std::ostringstream text;
  text << stream.rdbuf();
  return {path.string(), text.str()};
}

StudySource default_study_source() { return {"<built-in default>", kDefaultStudy}; }

}  // namespace roverlab::studies
