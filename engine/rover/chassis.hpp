// Chassis description: the immutable model of a rover as plain definition structs (the Box2D
// "def" idea, the MuJoCo mjModel side), SI on every field, defaults in class.
//
// A chassis is a tree of rigid bodies joined by hinges (or welded), with wheels on some of the
// bodies. Everything is given in the CHASSIS FRAME at the START POSE: x forward, y left, z up
// (docs/model.md §1 wheel-frame axes for a rover facing +x), every joint angle zero. ode_rover.hpp
// places that frame on the terrain. The start pose is therefore the zero of every joint angle,
// and joint limits must contain 0.
//
// Bodies carry their mass properties as a CAD exporter gives them: centre of mass in body axes
// and the inertia tensor about the COM in body axes, accepted as they are (only physical
// admissibility, positive definiteness, is checked; no symmetrisation or triangle clamp).
//
// validate() collects every problem at once, each with the JSON Pointer of the bad value
// ("/wheels/2/radius_m: expected ..., found ..."), and checks every number against its physical
// range (ChassisRanges in constants.hpp, each with unit and reason); read_chassis() reads the
// JSON form with the strict field readers of common/json_fields.hpp and runs validate() on the
// result.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "common/json_fields.hpp"
#include "engine/terramechanics/wheel.hpp"

namespace roverlab::rover {

/// A vector in the frame its field name says [unit in the field name].
struct Vec3 {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
};

/// A unit quaternion (w, x, y, z) [-]: rotation from body axes to chassis axes.
struct Quaternion {
  double w = 1.0;
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
};

/// Inertia tensor about the centre of mass, in body axes [kg m^2]; must be positive definite.
/// Products of inertia are the tensor entries (I_xy = -sum m x y), as CAD tools export them.
struct Inertia {
  double xx_kg_m2 = 1.0;
  double yy_kg_m2 = 1.0;
  double zz_kg_m2 = 1.0;
  double xy_kg_m2 = 0.0;
  double xz_kg_m2 = 0.0;
  double yz_kg_m2 = 0.0;
};

/// One rigid body.
struct BodySpec {
  /// Unique name, non-empty (joints and wheels refer to it).
  std::string name;
  /// Mass [kg], > 0.
  double mass_kg = 1.0;
  /// Centre of mass relative to the body origin, in body axes [m].
  Vec3 com_m{};
  /// Inertia about the centre of mass, body axes [kg m^2].
  Inertia inertia{};
  /// Body origin in the chassis frame at the start pose [m].
  Vec3 position_m{};
  /// Orientation of the body axes in the chassis frame at the start pose (unit quaternion).
  Quaternion orientation{};
};

enum class JointType {
  /// Welds child to parent (no motion).
  fixed,
  /// Free hinge (suspension pivot: bogie, rocker); optional friction torque.
  passive_revolute,
  /// Motored hinge (steering, walking, drive): a velocity-controlled motor with a torque limit.
  actuated_revolute,
};

/// What an actuated hinge is for (locomotion gaits address joints by role).
enum class JointRole {
  none,
  steering,
  walking,
  drive,
};

/// Hinge angle limits [rad] on the angle of the child relative to the parent about the axis,
/// zero at the start pose; lower <= 0 <= upper. Infinite = no stop.
struct JointLimits {
  double lower_rad = -std::numeric_limits<double>::infinity();
  double upper_rad = std::numeric_limits<double>::infinity();
};

/// The drive train of an actuated hinge: a brushed DC motor behind a gearbox, and its
/// controller gains (actuator.hpp for the control law and the energy account).
/// DC motor (e.g. Hughes, "Electric Motors and Drives", 4th ed., ch. 3): armature current
/// I = tau_m / k_t, back-EMF k_t omega_m (SI: k_e = k_t), terminal voltage V = R I + k_t omega_m;
/// gearbox ratio N (omega_m = N omega_joint) and efficiency eta (tau_joint = eta N tau_m when
/// the motor drives the load, tau_joint = N tau_m / eta when the load back-drives the motor).
struct MotorSpec {
  /// Torque constant k_t [N m/A], > 0 (also the back-EMF constant [V s/rad]).
  double torque_constant_Nm_A = 0.03;
  /// Armature resistance R [ohm], > 0.
  double resistance_ohm = 1.0;
  /// Supply voltage limit |V| <= voltage_limit_V [V], > 0.
  double voltage_limit_V = 24.0;
  /// Current limit |I| <= current_limit_A [A], > 0 (driver or winding limit).
  double current_limit_A = 5.0;
  /// Gear ratio N [-] >= 1 (motor turns per joint turn) and efficiency eta in (0, 1].
  double gear_ratio = 100.0;
  double gear_efficiency = 0.7;
  /// Rotor inertia J_r [kg m^2] >= 0. The rotor turns N times faster than the joint, so it adds
  /// N^2 J_r to the child body's inertia about the joint axis (reflected inertia;
  /// topology.hpp); for a high-ratio wheel drive it exceeds the wheel's own spin inertia.
  double rotor_inertia_kg_m2 = 3.33e-6;
  /// PI speed controller on the joint rate: tau = Kp e + Ki integral(e dt), e = rate error.
  /// Kp [N m s/rad] > 0, Ki [N m/rad] >= 0.
  double speed_gain_Nms_rad = 50.0;
  double speed_integral_gain_Nm_rad = 500.0;
  /// Position loop of steering and walking joints: rate setpoint = feed-forward +
  /// position_gain (angle target - angle), limited to max_rate_rad_s. [1/s] > 0, [rad/s] > 0.
  double position_gain_1_s = 10.0;
  double max_rate_rad_s = 2.0;
};

/// One joint between two bodies.
struct JointSpec {
  /// Unique name, non-empty.
  std::string name;
  JointType type = JointType::passive_revolute;
  /// Role of an actuated hinge (none for passive and fixed joints).
  JointRole role = JointRole::none;
  /// Parent and child body names (must exist and differ). The angle is child about axis
  /// relative to parent.
  std::string parent;
  std::string child;
  /// Hinge anchor in the chassis frame at the start pose [m] (ignored for fixed).
  Vec3 anchor_m{};
  /// Hinge axis in the chassis frame [-], non-zero (normalised when built; ignored for fixed).
  Vec3 axis{0.0, 1.0, 0.0};
  JointLimits limits{};
  /// Joint torque limit [N m], > 0 (actuated only): the gearbox output rating. The usable
  /// torque is the least of this and the motor's current and voltage limits (MotorSpec).
  double max_torque_Nm = 100.0;
  /// Motor, gearbox and controller of an actuated joint (ignored for passive and fixed).
  MotorSpec motor{};
  /// Friction torque of a passive hinge [N m], >= 0 (0 = frictionless).
  double friction_torque_Nm = 0.0;
};

/// A wheel: a body whose drive hinge is its axle.
struct WheelSpec {
  /// Unique name, non-empty.
  std::string name;
  /// The wheel body (must exist; it is the child of drive_joint).
  std::string body;
  /// Rim radius [m], > 0.
  double radius_m = 0.1;
  /// Rim width [m], > 0.
  double width_m = 0.1;
  terramechanics::Grousers grousers{};
  /// The revolute joint whose axis is the axle and whose anchor is the wheel centre; its child
  /// must be `body`. Usually actuated with role drive; passive = an undriven wheel.
  std::string drive_joint;
};

/// A differential (MER rocker-bogie): the hinge angles of joint_a and joint_b are held
/// opposite, theta_a + theta_b = 0, by a stiff torsional spring-damper on their sum (a penalty
/// form applied every step by OdeRover; ODE has no joint-coupling constraint).
struct DifferentialSpec {
  std::string name;
  std::string joint_a;
  std::string joint_b;
  /// Stiffness on theta_a + theta_b [N m/rad], > 0.
  double stiffness_Nm_rad = 2.0e4;
  /// Damping on the rate of theta_a + theta_b [N m s/rad], >= 0.
  double damping_Nms_rad = 5.0e2;
};

/// The whole chassis.
struct ChassisSpec {
  /// Design name (a built-in name or the user's), for messages and results.
  std::string name;
  std::vector<BodySpec> bodies;
  std::vector<JointSpec> joints;
  std::vector<WheelSpec> wheels;
  std::vector<DifferentialSpec> differentials;

  /// Every problem, one message each, "POINTER: expected ..., found ..." with the JSON Pointer
  /// of the bad value in the JSON form ("/wheels/2/radius_m"). Empty if valid.
  [[nodiscard]] std::vector<std::string> validate() const;
  /// The same checks, added to `sink` (used by the JSON reader; `pointer` prefixes each path).
  void validate_into(input::ErrorSink& sink, const std::string& pointer = "") const;

  /// Total mass [kg].
  [[nodiscard]] double total_mass_kg() const;
  /// Index of the body / joint / wheel with this name, or -1.
  [[nodiscard]] int body_index(const std::string& body_name) const;
  [[nodiscard]] int joint_index(const std::string& joint_name) const;
};

[[nodiscard]] std::string_view to_string(JointType type);
[[nodiscard]] std::string_view to_string(JointRole role);

/// Reads a chassis from its JSON form: {"name", "bodies": [...], "joints": [...],
/// "wheels": [...], "differentials": [...]} with the keys of the structs above (vectors as
/// [x, y, z], the orientation as "orientation_wxyz": [w, x, y, z], inertia as
/// {"xx_kg_m2", ...}, limits as {"lower_deg", "upper_deg"}). Unknown keys are errors.
/// @throws input::InputErrors with every reading and validate() error (file, JSON Pointer).
[[nodiscard]] ChassisSpec read_chassis(const input::Json& document, const std::string& file,
                                       const std::string& pointer = "");
/// Reads a chassis file (parse_json_text + read_chassis).
[[nodiscard]] ChassisSpec read_chassis_file(const std::string& path);

}  // namespace roverlab::rover
