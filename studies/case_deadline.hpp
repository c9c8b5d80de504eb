// The wall-clock limit of one case (study key "time_limit_s", read by every study type), so
// that one runaway case cannot stall a sweep: the study starts a CaseDeadline when a case
// starts and hands it (or a predicate over it) to the long loops of the case, which look at it
// every kCheckEverySteps steps; a loop past the deadline stops and the case is recorded as
// failed_time_limit, with a message naming the limit and the simulated time reached. The other
// cases of a sweep are unaffected (each has its own deadline).
//
// Only this layer reads the clock: engine/terramechanics never does, engine/rig takes a
// stop predicate from its caller. A case that meets its limit depends on the machine's speed
// by construction; the default (an hour) is far above any case the built-in studies make, so it
// stops only a case that would not have ended.
#pragma once

#include <chrono>
#include <stdexcept>
#include <string>

#include "common/json_fields.hpp"

namespace roverlab::studies {

struct TimeLimits {
  /// Default wall-clock limit of one case [s]: an hour. The longest built-in cases (a max_slope
  /// search of 45 s walking runs) take ~15 core-seconds, a dynamic single-wheel case ~15 ms.
  static constexpr double kDefault_s = 3600.0;
  /// Simulation steps between two looks at the clock [-]: a rover step costs ~16 us and a rig
  /// step ~3 us, so the clock (~20 ns a read) costs < 0.01 % and a limit is met within ~1 ms.
  static constexpr long kCheckEverySteps = 64;
};

/// A wall-clock deadline started at construction (std::chrono::steady_clock).
class CaseDeadline {
 public:
  /// limit_s > 0 and finite [s] (validated by the readers; "time_limit_s").
  explicit CaseDeadline(double limit_s)
      : limit_s_(limit_s), start_(std::chrono::steady_clock::now()) {}
  /// Whether more than limit_s of wall-clock time has passed since construction.
  [[nodiscard]] bool expired() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count() >
           limit_s_;
  }
  [[nodiscard]] double limit_s() const { return limit_s_; }

 private:
  double limit_s_;
  std::chrono::steady_clock::time_point start_;
};

/// "time limit: the case ran longer than "time_limit_s" = 0.001 s of wall-clock time; stopped
/// at simulated time 0.128 s (settling)" (`where` may be empty; a NaN simulated time, for a
/// case without one such as a quasi-static pass, is left out).
[[nodiscard]] std::string time_limit_message(double limit_s, double simulated_time_s,
                                             const std::string& where);

/// Thrown by a loop past its deadline (run_rover), caught by the study's run_case, which
/// records failed_time_limit with what(): it unwinds a search of several runs at once.
class TimeLimitReached : public std::runtime_error {
 public:
  TimeLimitReached(double limit_s, double simulated_time_s, const std::string& where)
      : std::runtime_error(time_limit_message(limit_s, simulated_time_s, where)),
        limit_s_(limit_s),
        simulated_time_s_(simulated_time_s),
        where_(where) {}
  [[nodiscard]] double limit_s() const { return limit_s_; }
  /// Simulated time of the run that met the limit, when it stopped [s].
  [[nodiscard]] double simulated_time_s() const { return simulated_time_s_; }
  /// Where it stopped ("settling", ...).
  [[nodiscard]] const std::string& where() const { return where_; }
  /// The same stop with more context: "settling" -> "settling, run 3 of the search".
  [[nodiscard]] TimeLimitReached with_context(const std::string& context) const {
    return {limit_s_, simulated_time_s_, where_.empty() ? context : where_ + ", " + context};
  }

 private:
  double limit_s_;
  double simulated_time_s_;
  std::string where_;
};

/// Reads "time_limit_s" (optional; a finite number > 0, in s) of a study object into limit_s.
void read_time_limit(input::FieldReader& reader, double& limit_s);

}  // namespace roverlab::studies
