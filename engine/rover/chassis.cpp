// Chassis description: validation (every error, with its JSON Pointer) and the strict JSON
// reader (see chassis.hpp).
// Blocks:
//  [C1] small vector helpers and message text;
//  [C2] validate_into: bodies, joints, tree structure, wheels (incl. overlap), differentials;
//  [C3] the JSON reader: one FieldReader per object, arrays walked with their pointers.
#include "engine/rover/chassis.hpp"

#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "engine/rover/constants.hpp"

namespace roverlab::rover {
namespace {

using input::ErrorSink;
using input::format_number;
using input::Json;
using input::Range;

// Relative tolerance on |q| = 1 for a given orientation [-]: CAD exports print 6–9 digits.
constexpr double kQuaternionNormTolerance = 1e-6;

// [C1] Helpers.
double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3 minus(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
bool finite(const Vec3& a) {
  return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z);
}
std::string text(const Vec3& a) {
  std::string out("[");  // appended piecewise: GCC 12 warns falsely on "lit" + string&&
  out += format_number(a.x);
  out += ", ";
  out += format_number(a.y);
  out += ", ";
  out += format_number(a.z);
  out += "]";
  return out;
}
std::string quoted(const std::string& s) { return "\"" + s + "\""; }
std::string index_pointer(const std::string& base, const char* array, std::size_t i) {
  return base + "/" + array + "/" + std::to_string(i);
}
bool is_revolute(JointType type) {
  return type == JointType::passive_revolute || type == JointType::actuated_revolute;
}

using R = ChassisRanges;

// One number against its physical range (constants.hpp ChassisRanges); reports it at `pointer`.
bool check_range(ErrorSink& sink, const std::string& pointer, double value, double lo, double hi,
                 const char* unit) {
  const Range range = Range::closed(lo, hi);
  if (range.contains(value)) return true;
  sink.add(pointer, range.describe(unit), format_number(value));
  return false;
}
// Each coordinate of a point within the chassis extent.
bool check_point(ErrorSink& sink, const std::string& pointer, const Vec3& v) {
  const double m = R::kMaxExtent_m;
  const bool ok = std::abs(v.x) <= m && std::abs(v.y) <= m && std::abs(v.z) <= m;
  if (!ok) {
    sink.add(pointer, "a point with every coordinate in [-" + format_number(m) + ", " +
                          format_number(m) + "] [m]",
             text(v));
  }
  return ok;
}

// Leading principal minors of the symmetric tensor (Sylvester's criterion).
bool positive_definite(const Inertia& i) {
  const double m1 = i.xx_kg_m2;
  const double m2 = i.xx_kg_m2 * i.yy_kg_m2 - i.xy_kg_m2 * i.xy_kg_m2;
  const double m3 = i.xx_kg_m2 * (i.yy_kg_m2 * i.zz_kg_m2 - i.yz_kg_m2 * i.yz_kg_m2) -
                    i.xy_kg_m2 * (i.xy_kg_m2 * i.zz_kg_m2 - i.yz_kg_m2 * i.xz_kg_m2) +
                    i.xz_kg_m2 * (i.xy_kg_m2 * i.yz_kg_m2 - i.yy_kg_m2 * i.xz_kg_m2);
  return m1 > 0.0 && m2 > 0.0 && m3 > 0.0;
}

// Name -> first index, reporting empty and duplicate names.
std::map<std::string, std::size_t> index_names(const std::vector<std::string>& names,
                                                const std::string& base, const char* array,
                                                ErrorSink& sink) {
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string pointer = index_pointer(base, array, i) + "/name";
    if (names[i].empty()) {
      sink.add(pointer, "a non-empty name", "an empty string");
      continue;
    }
    const auto [it, inserted] = index.emplace(names[i], i);
    if (!inserted) {
      sink.add(pointer, "a name not used by another entry of /" + std::string(array),
               quoted(names[i]) + " (also entry " + std::to_string(it->second) + ")");
    }
  }
  return index;
}

}  // namespace

std::string_view to_string(JointType type) {
  switch (type) {
    case JointType::fixed: return "fixed";
    case JointType::passive_revolute: return "passive_revolute";
    case JointType::actuated_revolute: return "actuated_revolute";
  }
  return "unknown";
}

std::string_view to_string(JointRole role) {
  switch (role) {
    case JointRole::none: return "none";
    case JointRole::steering: return "steering";
    case JointRole::walking: return "walking";
    case JointRole::drive: return "drive";
  }
  return "unknown";
}

double ChassisSpec::total_mass_kg() const {
  double total = 0.0;
  for (const BodySpec& body : bodies) total += body.mass_kg;
  return total;
}

int ChassisSpec::body_index(const std::string& body_name) const {
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    if (bodies[i].name == body_name) return static_cast<int>(i);
  }
  return -1;
}

int ChassisSpec::joint_index(const std::string& joint_name) const {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == joint_name) return static_cast<int>(i);
  }
  return -1;
}

// [C2] Every check, in document order.
namespace {
// A motor's parameters (chassis.hpp MotorSpec), each with its admissible range.
void validate_motor(const MotorSpec& m, const std::string& p, ErrorSink& sink) {
  check_range(sink, p + "/torque_constant_Nm_A", m.torque_constant_Nm_A,
              R::kMinTorqueConstant_Nm_A, R::kMaxTorqueConstant_Nm_A, "N m/A");
  check_range(sink, p + "/resistance_ohm", m.resistance_ohm, R::kMinResistance_ohm,
              R::kMaxResistance_ohm, "ohm");
  check_range(sink, p + "/voltage_limit_V", m.voltage_limit_V, R::kMinVoltage_V,
              R::kMaxVoltage_V, "V");
  check_range(sink, p + "/current_limit_A", m.current_limit_A, R::kMinCurrent_A,
              R::kMaxCurrent_A, "A");
  check_range(sink, p + "/gear_ratio", m.gear_ratio, 1.0, R::kMaxGearRatio, "-");
  check_range(sink, p + "/gear_efficiency", m.gear_efficiency, R::kMinGearEfficiency, 1.0, "-");
  check_range(sink, p + "/rotor_inertia_kg_m2", m.rotor_inertia_kg_m2, 0.0,
              R::kMaxRotorInertia_kg_m2, "kg m^2");
  check_range(sink, p + "/speed_gain_Nms_rad", m.speed_gain_Nms_rad, R::kMinSpeedGain_Nms_rad,
              R::kMaxSpeedGain_Nms_rad, "N m s/rad");
  check_range(sink, p + "/speed_integral_gain_Nm_rad", m.speed_integral_gain_Nm_rad, 0.0,
              R::kMaxIntegralGain_Nm_rad, "N m/rad");
  check_range(sink, p + "/position_gain_1_s", m.position_gain_1_s, R::kMinPositionGain_1_s,
              R::kMaxPositionGain_1_s, "1/s");
  check_range(sink, p + "/max_rate_rad_s", m.max_rate_rad_s, R::kMinRate_rad_s, R::kMaxRate_rad_s,
              "rad/s");
}
}  // namespace

void ChassisSpec::validate_into(ErrorSink& sink, const std::string& base) const {
  // Bodies: names, mass, inertia, pose.
  if (bodies.empty()) sink.add(base + "/bodies", "at least one body", "an empty list");
  std::vector<std::string> body_names;
  for (const BodySpec& body : bodies) body_names.push_back(body.name);
  const auto body_of = index_names(body_names, base, "bodies", sink);
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const BodySpec& body = bodies[i];
    const std::string p = index_pointer(base, "bodies", i);
    check_range(sink, p + "/mass_kg", body.mass_kg, R::kMinMass_kg, R::kMaxMass_kg, "kg");
    const Inertia& tensor = body.inertia;
    bool inertia_in_range = true;
    for (const auto& [key, value, lo] :
         {std::tuple<const char*, double, double>{"xx_kg_m2", tensor.xx_kg_m2, R::kMinInertia_kg_m2},
          {"yy_kg_m2", tensor.yy_kg_m2, R::kMinInertia_kg_m2},
          {"zz_kg_m2", tensor.zz_kg_m2, R::kMinInertia_kg_m2},
          {"xy_kg_m2", tensor.xy_kg_m2, -R::kMaxInertia_kg_m2},
          {"xz_kg_m2", tensor.xz_kg_m2, -R::kMaxInertia_kg_m2},
          {"yz_kg_m2", tensor.yz_kg_m2, -R::kMaxInertia_kg_m2}}) {
      inertia_in_range = check_range(sink, p + "/inertia/" + key, value, lo,
                                     R::kMaxInertia_kg_m2, "kg m^2") &&
                         inertia_in_range;
    }
    if (inertia_in_range && !positive_definite(body.inertia)) {
      const Inertia& t = body.inertia;
      sink.add(p + "/inertia",
               "a positive-definite inertia tensor about the COM [kg m^2] (leading minors > 0)",
               "xx " + format_number(t.xx_kg_m2) + ", yy " + format_number(t.yy_kg_m2) +
                   ", zz " + format_number(t.zz_kg_m2) + ", xy " + format_number(t.xy_kg_m2) +
                   ", xz " + format_number(t.xz_kg_m2) + ", yz " + format_number(t.yz_kg_m2));
    }
    check_point(sink, p + "/com_m", body.com_m);
    check_point(sink, p + "/position_m", body.position_m);
    const Quaternion& q = body.orientation;
    const double q_norm = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    if (!(std::abs(q_norm - 1.0) <= kQuaternionNormTolerance)) {
      sink.add(p + "/orientation_wxyz", "a unit quaternion [w, x, y, z] (norm 1 +- 1e-6)",
               "norm " + format_number(q_norm));
    }
  }

  // Joints: names, bodies, axis, limits, motor.
  std::vector<std::string> joint_names;
  for (const JointSpec& joint : joints) joint_names.push_back(joint.name);
  const auto joint_of = index_names(joint_names, base, "joints", sink);
  std::vector<int> parent_joint_of_body(bodies.size(), -1);
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const JointSpec& joint = joints[i];
    const std::string p = index_pointer(base, "joints", i);
    const bool parent_known = body_of.count(joint.parent) != 0;
    const bool child_known = body_of.count(joint.child) != 0;
    if (!parent_known) {
      sink.add(p + "/parent", "the name of a body in /bodies", quoted(joint.parent));
    }
    if (!child_known) {
      sink.add(p + "/child", "the name of a body in /bodies", quoted(joint.child));
    }
    if (parent_known && child_known && joint.parent == joint.child) {
      sink.add(p + "/child", "a body other than the parent", quoted(joint.child));
    } else if (child_known) {
      int& parent_joint = parent_joint_of_body[body_of.at(joint.child)];
      if (parent_joint >= 0) {
        sink.add(p + "/child",
                 "a body that is the child of one joint only (the chassis is a tree; use a "
                 "differential for coupled joints)",
                 quoted(joint.child) + " (already the child of joint " +
                     std::to_string(parent_joint) + ")");
      } else {
        parent_joint = static_cast<int>(i);
      }
    }
    if (joint.type == JointType::fixed) {
      if (joint.role != JointRole::none) {
        sink.add(p + "/role", "no role for a fixed joint", std::string(to_string(joint.role)));
      }
      continue;
    }
    check_point(sink, p + "/anchor_m", joint.anchor_m);
    const double axis_length = norm(joint.axis);
    if (!(axis_length >= R::kMinAxisLength && axis_length <= R::kMaxAxisLength)) {
      sink.add(p + "/axis",
               "a direction of length in [" + format_number(R::kMinAxisLength) + ", " +
                   format_number(R::kMaxAxisLength) + "]",
               text(joint.axis));
    }
    // Limits: the start pose (angle 0) inside, at most one turn; infinite = no stop.
    const JointLimits& limits = joint.limits;
    const double lower_deg = limits.lower_rad * 180.0 / std::numbers::pi;
    const double upper_deg = limits.upper_rad * 180.0 / std::numbers::pi;
    if (!(lower_deg <= 0.0 && (lower_deg >= -R::kMaxLimit_deg || std::isinf(lower_deg)))) {
      sink.add(p + "/limits/lower_deg",
               "a lower limit in [-" + format_number(R::kMaxLimit_deg) +
                   ", 0] deg (the start pose is angle 0 and must lie inside the limits)",
               format_number(lower_deg) + " deg");
    }
    if (!(upper_deg >= 0.0 && (upper_deg <= R::kMaxLimit_deg || std::isinf(upper_deg)))) {
      sink.add(p + "/limits/upper_deg",
               "an upper limit in [0, " + format_number(R::kMaxLimit_deg) +
                   "] deg (the start pose is angle 0 and must lie inside the limits)",
               format_number(upper_deg) + " deg");
    }
    if (joint.type == JointType::actuated_revolute) {
      if (joint.role == JointRole::none) {
        sink.add(p + "/role", "one of \"steering\" \"walking\" \"drive\" for an actuated joint",
                 "none");
      }
      const Range rating{0.0, R::kMaxJointTorque_Nm, false, true};
      if (!rating.contains(joint.max_torque_Nm)) {
        sink.add(p + "/max_torque_Nm", rating.describe("N m"), format_number(joint.max_torque_Nm));
      }
      validate_motor(joint.motor, p + "/motor", sink);
    } else {
      if (joint.role != JointRole::none) {
        sink.add(p + "/role", "no role for a passive joint", std::string(to_string(joint.role)));
      }
      check_range(sink, p + "/friction_torque_Nm", joint.friction_torque_Nm, 0.0,
                  R::kMaxJointTorque_Nm, "N m");
    }
  }

  // Tree: exactly one root body (no parent joint), and every body reachable from it.
  std::vector<std::size_t> roots;
  for (std::size_t b = 0; b < bodies.size(); ++b) {
    if (parent_joint_of_body[b] < 0) roots.push_back(b);
  }
  if (roots.size() > 1) {
    for (std::size_t k = 1; k < roots.size(); ++k) {
      sink.add(index_pointer(base, "bodies", roots[k]),
               "a body connected by a joint to the chassis (only one root body, \"" +
                   bodies[roots[0]].name + "\", may have no parent joint)",
               quoted(bodies[roots[k]].name) + " with no parent joint");
    }
  }

  // Wheels: body, size, grousers, drive joint.
  std::vector<std::string> wheel_names;
  for (const WheelSpec& wheel : wheels) wheel_names.push_back(wheel.name);
  (void)index_names(wheel_names, base, "wheels", sink);
  std::vector<bool> wheel_geometry_known(wheels.size(), false);
  std::vector<Vec3> centre_m(wheels.size());
  std::vector<Vec3> axle(wheels.size());
  for (std::size_t i = 0; i < wheels.size(); ++i) {
    const WheelSpec& wheel = wheels[i];
    const std::string p = index_pointer(base, "wheels", i);
    const bool body_known = body_of.count(wheel.body) != 0;
    if (!body_known) sink.add(p + "/body", "the name of a body in /bodies", quoted(wheel.body));
    const bool radius_ok = check_range(sink, p + "/radius_m", wheel.radius_m,
                                       R::kMinWheelSize_m, R::kMaxWheelSize_m, "m");
    const bool width_ok = check_range(sink, p + "/width_m", wheel.width_m, R::kMinWheelSize_m,
                                      R::kMaxWheelSize_m, "m");
    const bool size_ok = radius_ok && width_ok;
    if (wheel.grousers.count < 0 || wheel.grousers.count > R::kMaxGrouserCount) {
      sink.add(p + "/grousers/count",
               "a whole number in [0, " + std::to_string(R::kMaxGrouserCount) + "]",
               std::to_string(wheel.grousers.count));
    }
    check_range(sink, p + "/grousers/height_m", wheel.grousers.height_m, 0.0,
                R::kMaxGrouserHeight_m, "m");
    check_range(sink, p + "/grousers/tread_ratio", wheel.grousers.tread_ratio, 0.0, 1.0, "-");
    const auto joint_it = joint_of.find(wheel.drive_joint);
    if (joint_it == joint_of.end()) {
      sink.add(p + "/drive_joint", "the name of a joint in /joints", quoted(wheel.drive_joint));
      continue;
    }
    const JointSpec& drive = joints[joint_it->second];
    if (!is_revolute(drive.type)) {
      sink.add(p + "/drive_joint", "a revolute joint (its axis is the axle)",
               quoted(wheel.drive_joint) + " of type " + std::string(to_string(drive.type)));
      continue;
    }
    if (body_known && drive.child != wheel.body) {
      sink.add(p + "/drive_joint", "a joint whose child is the wheel body " + quoted(wheel.body),
               quoted(wheel.drive_joint) + " with child " + quoted(drive.child));
    }
    const double axis_length = norm(drive.axis);
    if (size_ok && axis_length > 0.0 && std::isfinite(axis_length) && finite(drive.anchor_m)) {
      wheel_geometry_known[i] = true;
      centre_m[i] = drive.anchor_m;
      axle[i] = {drive.axis.x / axis_length, drive.axis.y / axis_length,
                 drive.axis.z / axis_length};
    }
  }
  // Overlap at the start pose: wheel j intersects wheel i when its centre lies within the
  // half-widths along i's axle AND within the sum of radii across it (exact for parallel axles,
  // the case of every rover at its start pose; conservative otherwise).
  for (std::size_t j = 0; j < wheels.size(); ++j) {
    for (std::size_t i = 0; i < j; ++i) {
      if (!wheel_geometry_known[i] || !wheel_geometry_known[j]) continue;
      const Vec3 d = minus(centre_m[j], centre_m[i]);
      const double along_m = dot(d, axle[i]);
      const Vec3 across{d.x - along_m * axle[i].x, d.y - along_m * axle[i].y,
                        d.z - along_m * axle[i].z};
      const double half_widths_m = 0.5 * (wheels[i].width_m + wheels[j].width_m);
      const double radii_m = wheels[i].radius_m + wheels[j].radius_m;
      if (std::abs(along_m) < half_widths_m && norm(across) < radii_m) {
        sink.add(index_pointer(base, "wheels", j),
                 "a wheel clear of wheel " + quoted(wheels[i].name) +
                     " at the start pose (centre distance along the axle >= " +
                     format_number(half_widths_m) + " m or across it >= " +
                     format_number(radii_m) + " m)",
                 "along " + format_number(std::abs(along_m)) + " m, across " +
                     format_number(norm(across)) + " m");
      }
    }
  }

  // Differentials: two distinct revolute joints, positive stiffness.
  for (std::size_t i = 0; i < differentials.size(); ++i) {
    const DifferentialSpec& diff = differentials[i];
    const std::string p = index_pointer(base, "differentials", i);
    for (const auto& [key, joint_name] :
         {std::pair<const char*, const std::string&>{"joint_a", diff.joint_a},
          std::pair<const char*, const std::string&>{"joint_b", diff.joint_b}}) {
      const auto it = joint_of.find(joint_name);
      if (it == joint_of.end() || !is_revolute(joints[it->second].type)) {
        sink.add(p + "/" + key, "the name of a revolute joint in /joints", quoted(joint_name));
      }
    }
    if (diff.joint_a == diff.joint_b) {
      sink.add(p + "/joint_b", "a joint other than joint_a", quoted(diff.joint_b));
    }
    check_range(sink, p + "/stiffness_Nm_rad", diff.stiffness_Nm_rad,
                R::kMinDifferentialStiffness_Nm_rad, R::kMaxDifferentialStiffness_Nm_rad,
                "N m/rad");
    check_range(sink, p + "/damping_Nms_rad", diff.damping_Nms_rad, 0.0,
                R::kMaxDifferentialDamping_Nms_rad, "N m s/rad");
  }
}

std::vector<std::string> ChassisSpec::validate() const {
  ErrorSink sink("");
  validate_into(sink);
  std::vector<std::string> messages;
  for (const input::InputError& error : sink.errors()) {
    messages.push_back((error.pointer.empty() ? std::string("(document)") : error.pointer) +
                       ": expected " + error.expected + ", found " + error.found);
  }
  return messages;
}

// [C3] The JSON reader.
namespace {

// A fixed-length array of numbers at `key` into `values` (absent: unchanged).
void read_numbers(input::FieldReader& reader, std::string_view key, double* values,
                  std::size_t count, std::string_view unit) {
  const Json* member = reader.member(key);
  if (member == nullptr) return;
  const std::string expected =
      "an array of " + std::to_string(count) + " numbers [" + std::string(unit) + "]";
  if (!member->is_array() || member->size() != count) {
    reader.sink().add(reader.pointer(key), expected, input::describe_value(*member));
    return;
  }
  for (std::size_t i = 0; i < count; ++i) {
    const Json& element = (*member)[i];
    if (!element.is_number()) {
      reader.sink().add(reader.pointer(key) + "/" + std::to_string(i), "a number [" +
                        std::string(unit) + "]", input::describe_value(element));
      continue;
    }
    values[i] = element.get<double>();
  }
}
void read_vec3(input::FieldReader& reader, std::string_view key, Vec3& v, std::string_view unit) {
  double values[3] = {v.x, v.y, v.z};
  read_numbers(reader, key, values, 3, unit);
  v = {values[0], values[1], values[2]};
}

// The array at `key` (absent: empty), each element passed to `read_one(element, pointer)`.
template <class ReadOne>
void read_array(input::FieldReader& reader, std::string_view key, bool required,
                ReadOne&& read_one) {
  const Json* member = reader.member(key);
  if (member == nullptr) {
    if (required && reader.is_object()) {
      reader.sink().add(reader.pointer(key), "an array", "nothing (the key is required)");
    }
    return;
  }
  if (!member->is_array()) {
    reader.sink().add(reader.pointer(key), "an array", input::describe_value(*member));
    return;
  }
  for (std::size_t i = 0; i < member->size(); ++i) {
    read_one((*member)[i], reader.pointer(key) + "/" + std::to_string(i));
  }
}

BodySpec read_body(const Json& object, const std::string& pointer, ErrorSink& sink) {
  BodySpec body{};
  input::FieldReader r(object, pointer, sink);
  r.text("name", body.name, true);
  r.number("mass_kg", body.mass_kg, Range::any(), "kg", true);
  read_vec3(r, "com_m", body.com_m, "m");
  if (const Json* inertia = r.member("inertia")) {
    input::FieldReader ri(*inertia, r.pointer("inertia"), sink);
    ri.number("xx_kg_m2", body.inertia.xx_kg_m2, Range::any(), "kg m^2", true);
    ri.number("yy_kg_m2", body.inertia.yy_kg_m2, Range::any(), "kg m^2", true);
    ri.number("zz_kg_m2", body.inertia.zz_kg_m2, Range::any(), "kg m^2", true);
    ri.number("xy_kg_m2", body.inertia.xy_kg_m2, Range::any(), "kg m^2");
    ri.number("xz_kg_m2", body.inertia.xz_kg_m2, Range::any(), "kg m^2");
    ri.number("yz_kg_m2", body.inertia.yz_kg_m2, Range::any(), "kg m^2");
    ri.finish();
  } else if (r.is_object()) {
    sink.add(r.pointer("inertia"), "an object {xx_kg_m2, yy_kg_m2, zz_kg_m2, ...}",
             "nothing (the key is required)");
  }
  read_vec3(r, "position_m", body.position_m, "m");
  double q[4] = {body.orientation.w, body.orientation.x, body.orientation.y, body.orientation.z};
  read_numbers(r, "orientation_wxyz", q, 4, "-");
  body.orientation = {q[0], q[1], q[2], q[3]};
  r.finish();
  return body;
}

JointSpec read_joint(const Json& object, const std::string& pointer, ErrorSink& sink) {
  JointSpec joint{};
  input::FieldReader r(object, pointer, sink);
  r.text("name", joint.name, true);
  r.choice("type", joint.type,
           {{"fixed", JointType::fixed},
            {"passive_revolute", JointType::passive_revolute},
            {"actuated_revolute", JointType::actuated_revolute}},
           true);
  r.choice("role", joint.role,
           {{"none", JointRole::none},
            {"steering", JointRole::steering},
            {"walking", JointRole::walking},
            {"drive", JointRole::drive}});
  r.text("parent", joint.parent, true);
  r.text("child", joint.child, true);
  read_vec3(r, "anchor_m", joint.anchor_m, "m");
  read_vec3(r, "axis", joint.axis, "-");
  if (const Json* limits = r.member("limits")) {
    input::FieldReader rl(*limits, r.pointer("limits"), sink);
    rl.angle_deg("lower_deg", joint.limits.lower_rad, Range::any());
    rl.angle_deg("upper_deg", joint.limits.upper_rad, Range::any());
    rl.finish();
  }
  r.number("max_torque_Nm", joint.max_torque_Nm, Range::any(), "N m");
  r.number("friction_torque_Nm", joint.friction_torque_Nm, Range::any(), "N m");
  if (const Json* motor = r.member("motor")) {
    input::FieldReader rm(*motor, r.pointer("motor"), sink);
    MotorSpec& m = joint.motor;
    rm.number("torque_constant_Nm_A", m.torque_constant_Nm_A, Range::any(), "N m/A");
    rm.number("resistance_ohm", m.resistance_ohm, Range::any(), "ohm");
    rm.number("voltage_limit_V", m.voltage_limit_V, Range::any(), "V");
    rm.number("current_limit_A", m.current_limit_A, Range::any(), "A");
    rm.number("gear_ratio", m.gear_ratio, Range::any(), "-");
    rm.number("gear_efficiency", m.gear_efficiency, Range::any(), "-");
    rm.number("rotor_inertia_kg_m2", m.rotor_inertia_kg_m2, Range::any(), "kg m^2");
    rm.number("speed_gain_Nms_rad", m.speed_gain_Nms_rad, Range::any(), "N m s/rad");
    rm.number("speed_integral_gain_Nm_rad", m.speed_integral_gain_Nm_rad, Range::any(), "N m/rad");
    rm.number("position_gain_1_s", m.position_gain_1_s, Range::any(), "1/s");
    rm.number("max_rate_rad_s", m.max_rate_rad_s, Range::any(), "rad/s");
    rm.finish();
  }
  r.finish();
  return joint;
}

WheelSpec read_wheel(const Json& object, const std::string& pointer, ErrorSink& sink) {
  WheelSpec wheel{};
  input::FieldReader r(object, pointer, sink);
  r.text("name", wheel.name, true);
  r.text("body", wheel.body, true);
  r.number("radius_m", wheel.radius_m, Range::any(), "m", true);
  r.number("width_m", wheel.width_m, Range::any(), "m", true);
  if (const Json* grousers = r.member("grousers")) {
    input::FieldReader rg(*grousers, r.pointer("grousers"), sink);
    rg.integer("count", wheel.grousers.count, -1000000, 1000000);
    rg.number("height_m", wheel.grousers.height_m, Range::any(), "m");
    rg.number("tread_ratio", wheel.grousers.tread_ratio, Range::any(), "-");
    rg.finish();
  }
  r.text("drive_joint", wheel.drive_joint, true);
  r.finish();
  return wheel;
}

DifferentialSpec read_differential(const Json& object, const std::string& pointer,
                                   ErrorSink& sink) {
  DifferentialSpec diff{};
  input::FieldReader r(object, pointer, sink);
  r.text("name", diff.name, true);
  r.text("joint_a", diff.joint_a, true);
  r.text("joint_b", diff.joint_b, true);
  r.number("stiffness_Nm_rad", diff.stiffness_Nm_rad, Range::any(), "N m/rad");
  r.number("damping_Nms_rad", diff.damping_Nms_rad, Range::any(), "N m s/rad");
  r.finish();
  return diff;
}

}  // namespace

ChassisSpec read_chassis(const Json& document, const std::string& file,
                         const std::string& pointer) {
  ErrorSink sink(file);
  ChassisSpec chassis{};
  input::FieldReader r(document, pointer, sink);
  r.text("name", chassis.name);
  read_array(r, "bodies", true, [&](const Json& element, const std::string& p) {
    chassis.bodies.push_back(read_body(element, p, sink));
  });
  read_array(r, "joints", false, [&](const Json& element, const std::string& p) {
    chassis.joints.push_back(read_joint(element, p, sink));
  });
  read_array(r, "wheels", true, [&](const Json& element, const std::string& p) {
    chassis.wheels.push_back(read_wheel(element, p, sink));
  });
  read_array(r, "differentials", false, [&](const Json& element, const std::string& p) {
    chassis.differentials.push_back(read_differential(element, p, sink));
  });
  r.finish();
  // Cross-checks on what was read (every element is kept, so indices match the document);
  // a value already reported by the reader is not reported again.
  ErrorSink checks(file);
  chassis.validate_into(checks, pointer);
  for (const input::InputError& error : checks.errors()) {
    bool already_reported = false;
    for (const input::InputError& earlier : sink.errors()) {
      already_reported = already_reported || earlier.pointer == error.pointer;
    }
    if (!already_reported) sink.add(error.pointer, error.expected, error.found);
  }
  sink.throw_if_any();
  return chassis;
}

ChassisSpec read_chassis_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    ErrorSink sink(path);
    sink.add("", "a readable JSON file", "a file that cannot be opened");
    sink.throw_if_any();
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  return read_chassis(input::parse_json_text(buffer.str(), path), path);
}

}  // namespace roverlab::rover
