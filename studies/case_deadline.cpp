// The wall-clock limit of one case (see case_deadline.hpp).
#include "studies/case_deadline.hpp"

#include <cmath>

namespace roverlab::studies {

std::string time_limit_message(double limit_s, double simulated_time_s, const std::string& where) {
  std::string text = "time limit: the case ran longer than \"time_limit_s\" = " +
                     input::format_number(limit_s) + " s of wall-clock time; stopped";
  if (!std::isnan(simulated_time_s)) {
    text += " at simulated time " + input::format_number(simulated_time_s) + " s";
  }
  return text + (where.empty() ? "" : " (" + where + ")");
}

void read_time_limit(input::FieldReader& reader, double& limit_s) {
  reader.number("time_limit_s", limit_s, input::Range::positive(), "s");
}

}  // namespace roverlab::studies
