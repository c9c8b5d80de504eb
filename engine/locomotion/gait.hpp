// Wheel-walking gaits as data: a one-off sequence of start stages followed by a cycle of
// stages repeated for ever; each stage moves some legs linearly between two angles and gives
// every wheel a control mode. RCAST paper (Bauer, Leung & Barfoot, "Development of a
// dynamic simulation tool for the ExoMars rover", i-SAIRAS 2005) §2.3 and its Table 1 define
// the modes and the ExoMars sequence; builtin_gaits.hpp has the built-in gaits.
//
// Legs are named by their WHEEL (WheelSpec::name: front_left, ... in the built-in designs); a
// wheel's leg is the walking joint on its chain to the chassis root (wheel_chain.hpp).
//
// GAIT CONVENTION for angles: positive = the leg swings its wheel FORWARD (towards chassis +x)
// of the walking pivot, 0 = the start pose. This is the sign of the paper's Table 1 ("the body
// is pivoted forward by pivoting the forks that support the wheels backward": stage 1 goes
// 0 -> -45 deg). The joint angle is s x (gait angle), s = walking_sign of wheel_chain.hpp
// (s = -1 for the built-in designs: axis +y, wheel below the pivot).
//
// LEG ANGLE REFERENCE (Gait::leg_angles): "joint" (default) = the walking joint's own angle,
// relative to the body carrying the joint (a bogie); "chassis_body" = the leg's angle relative
// to the ROOT body: the controller subtracts the pivots above the leg about parallel axes
// (wheel_chain.hpp), commanding joint angle = s x angle - sum c_k angle_k. That is what a
// parallelogram bogie does mechanically: ExoTeR's legs keep their orientation relative to the
// body when the bogie pivots (ESA's ExoTeR kinematics, ESA-PRL/exoter-exoter_kinematics
// ExoterKinematicModel.cpp: the body-to-contact rotation depends on the walking, steering and
// contact angles only; the passive angle only moves the leg's pivot). On the built-in rigid
// side-bogie beams, swinging the front and middle legs of one side together by the same joint
// angle only turns the bogie (the legs stay vertical, nothing moves): gaits that do that
// (ExoTeR side-by-side, axle-by-axle) need "chassis_body".
//
// Timeline: the start stages run once from t = 0, then the cycle stages repeat. During a stage
// a listed leg's target moves linearly from start to end; a leg not listed holds its last
// target (0 before it is first listed). validate_gait() requires the targets to be CONTINUOUS:
// every listed start equals the leg's target just before the stage, in the first pass of the
// cycle and in every later one (where the cycle's end flows into its beginning).
//
// JSON form (degrees in *_deg keys, seconds in *_s):
//   {"name": "...", "description": "...", "source": "...",
//    "leg_angles": "joint" | "chassis_body",           optional, default "joint"
//    "start_stages": [STAGE, ...],                      optional, run once
//    "stages":       [STAGE, ...]}                      required, non-empty, the cycle
//   STAGE = {"duration_s": 5,
//            "walking_deg": {"front_left": [0, -45], ...},   optional: [start, end] per leg
//            "wheels": {"front_left": "opposite_fork_rotation", ..., "*": "locked"}}
//   "*" in "wheels" = every wheel not named in that stage. Modes: "drive",
//   "rolling_constraint", "opposite_fork_rotation", "locked", "kinematic_rolling".
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/json_fields.hpp"
#include "engine/rover/chassis.hpp"

namespace roverlab::locomotion {

/// How a wheel's drive motor is commanded during a stage (paper §2.3; ids are the strings).
enum class WheelMode {
  /// The locomotion's wheel speed v / r (with traction control if enabled).
  drive,
  /// Tangential rim speed = the axle's longitudinal speed: the wheel rolls without slip along
  /// the ground as its axle is carried (a leg stepping forward, a wheel following the body).
  rolling_constraint,
  /// The wheel does not turn relative to the ground while its fork pivots: drive-joint rate =
  /// minus the fork's spin about the axle.
  opposite_fork_rotation,
  /// Drive joint held at rate 0 ("no rotation" in Table 1).
  locked,
  /// Rolling constraint on the PLANNED axle speed instead of the measured one: rim speed = the
  /// gait's kinematic ground speed of the axle (the body speed implied by the planted legs plus
  /// the leg's own swing, GaitTimeline::planned_axle_speed_m_s). The wheel is driven, so a
  /// stepping side cannot lag behind (ESA's ExoTeR control drives stepping wheels at the
  /// kinematic rate; with measured-speed rolling a side-by-side step only yaws the body).
  kinematic_rolling,
};
[[nodiscard]] std::string_view to_string(WheelMode mode);
/// The mode with this id, or nothing.
[[nodiscard]] std::optional<WheelMode> parse_wheel_mode(std::string_view id);
/// The mode ids, in declaration order.
[[nodiscard]] std::vector<std::string_view> wheel_mode_names();

/// The key of GaitStage::wheels meaning "every wheel not named in this stage".
inline constexpr std::string_view kOtherWheels = "*";

/// One leg's motion during a stage, gait convention [rad].
struct LegMove {
  /// Wheel name (the leg carrying it).
  std::string wheel;
  double start_rad = 0.0;
  double end_rad = 0.0;
};

/// One wheel's mode during a stage (wheel = a wheel name or kOtherWheels).
struct WheelModeEntry {
  std::string wheel;
  WheelMode mode = WheelMode::locked;
};

struct GaitStage {
  /// Duration [s], finite and > 0.
  double duration_s = 1.0;
  /// Moving legs; a leg at most once.
  std::vector<LegMove> legs;
  /// Modes; a wheel at most once.
  std::vector<WheelModeEntry> wheels;

  /// The leg's move in this stage, or nullptr.
  [[nodiscard]] const LegMove* leg(std::string_view wheel_name) const;
  /// The wheel's mode in this stage (named, else the "*" entry), or nothing.
  [[nodiscard]] std::optional<WheelMode> mode_of(std::string_view wheel_name) const;
};

/// What a gait angle is measured against (see the banner).
enum class LegAngleReference { joint, chassis_body };
[[nodiscard]] std::string_view to_string(LegAngleReference reference);

struct Gait {
  std::string name;
  std::string description;
  /// Where the sequence comes from (paper, table) and what is assumed.
  std::string source;
  /// Reference of the leg angles (see the banner).
  LegAngleReference leg_angles = LegAngleReference::joint;
  /// Run once from t = 0 (may be empty).
  std::vector<GaitStage> start_stages;
  /// The cycle, repeated after the start stages (non-empty).
  std::vector<GaitStage> stages;

  /// Sum of the start stages' durations [s].
  [[nodiscard]] double start_duration_s() const;
  /// Sum of the cycle stages' durations [s].
  [[nodiscard]] double cycle_duration_s() const;
};

/// Reads a gait from its JSON form (see the banner) into `sink` (pointer = the gait object's
/// JSON Pointer). Checks types, ranges and keys; the chassis-dependent checks and continuity
/// are validate_gait()'s.
[[nodiscard]] Gait read_gait(const input::Json& object, const std::string& pointer,
                             input::ErrorSink& sink);
/// The JSON form; read_gait(gait_json(g)) describes the same gait (legs and wheels come back
/// in key order; angles pass through degrees).
[[nodiscard]] input::Json gait_json(const Gait& gait);

/// Every problem of the gait on this chassis, added to `sink` with the JSON Pointer of the
/// gait's JSON form under `pointer`: at least one cycle stage; durations finite > 0; each leg
/// named once per stage, an existing wheel with a walking joint on its chain to the root whose
/// rotation moves the wheel along x; every target, converted to the joint angle s x angle,
/// within that joint's limits (for "chassis_body", at the start pose: the pivots above add to
/// it at run time, and the controller saturates at the limits); the targets continuous (banner); every wheel of the chassis
/// with a mode in every stage, only existing wheels (or "*") named, each once.
void validate_gait(const Gait& gait, const rover::ChassisSpec& chassis, const std::string& pointer,
                   input::ErrorSink& sink);

}  // namespace roverlab::locomotion
