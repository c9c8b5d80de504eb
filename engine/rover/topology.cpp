// Merged topology and combined mass properties (see topology.hpp for the rules and sources).
#include "engine/rover/topology.hpp"

#include <cmath>

#include "engine/rover/constants.hpp"

namespace roverlab::rover {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {
Vector3d eig(const Vec3& v) { return {v.x, v.y, v.z}; }
std::size_t index(int i) { return static_cast<std::size_t>(i); }
}  // namespace

Matrix3d inertia_matrix(const Inertia& inertia) {
  Matrix3d m;
  m << inertia.xx_kg_m2, inertia.xy_kg_m2, inertia.xz_kg_m2, inertia.xy_kg_m2, inertia.yy_kg_m2,
      inertia.yz_kg_m2, inertia.xz_kg_m2, inertia.yz_kg_m2, inertia.zz_kg_m2;
  return m;
}

Quaterniond rest_orientation(const BodySpec& body) {
  return Quaterniond(body.orientation.w, body.orientation.x, body.orientation.y,
                     body.orientation.z)
      .normalized();
}

bool can_reduce_wheel(const ChassisSpec& chassis, std::size_t w) {
  const std::string& body_name = chassis.wheels[w].body;
  const int drive = chassis.joint_index(chassis.wheels[w].drive_joint);
  const JointSpec& joint = chassis.joints[index(drive)];
  if (joint.type == JointType::fixed || std::isfinite(joint.limits.lower_rad) ||
      std::isfinite(joint.limits.upper_rad)) {
    return false;
  }
  for (std::size_t j = 0; j < chassis.joints.size(); ++j) {
    if (static_cast<int>(j) == drive) continue;
    if (chassis.joints[j].parent == body_name || chassis.joints[j].child == body_name) return false;
  }
  for (std::size_t o = 0; o < chassis.wheels.size(); ++o) {
    if (o != w && chassis.wheels[o].body == body_name) return false;
  }
  for (const DifferentialSpec& diff : chassis.differentials) {
    if (diff.joint_a == joint.name || diff.joint_b == joint.name) return false;
  }
  // Balanced: the COM on the axle line; axisymmetric: the tensor (chassis axes) equals
  // I_a a a^T + I_t (E - a a^T) with I_t the mean transverse moment.
  const BodySpec& spec = chassis.bodies[index(chassis.body_index(body_name))];
  const Quaterniond q = rest_orientation(spec);
  const Vector3d axle = eig(joint.axis).normalized();
  const Vector3d com = eig(spec.position_m) + q * eig(spec.com_m);
  const double scale_m = chassis.wheels[w].radius_m;
  if ((com - eig(joint.anchor_m)).cross(axle).norm() > kRotorBalanceTolerance * scale_m) return false;
  const Matrix3d r = q.toRotationMatrix();
  const Matrix3d chassis_inertia = r * inertia_matrix(spec.inertia) * r.transpose();
  const double axial = axle.dot(chassis_inertia * axle);
  const double transverse = 0.5 * (chassis_inertia.trace() - axial);
  const Matrix3d rotor = axial * axle * axle.transpose() +
                         transverse * (Matrix3d::Identity() - axle * axle.transpose());
  return (chassis_inertia - rotor).norm() <= kRotorBalanceTolerance * chassis_inertia.trace();
}

RoverTopology merge_topology(const ChassisSpec& chassis, bool reduced_wheel_spin,
                             const std::vector<std::string>& rigid_joints) {
  RoverTopology t;
  const std::size_t body_count = chassis.bodies.size();
  for (const WheelSpec& wheel : chassis.wheels) {
    t.wheel_body.push_back(chassis.body_index(wheel.body));
    t.wheel_joint.push_back(chassis.joint_index(wheel.drive_joint));
    t.wheel_carrier.push_back(chassis.body_index(chassis.joints[index(t.wheel_joint.back())].parent));
  }
  // Reduced wheels ride on their carrier.
  t.reduced.assign(chassis.wheels.size(), 0);
  t.spin_of_joint.assign(chassis.joints.size(), -1);
  t.spin_of_body.assign(body_count, -1);
  t.host.resize(body_count);
  for (std::size_t b = 0; b < body_count; ++b) t.host[b] = static_cast<int>(b);
  for (std::size_t w = 0; w < chassis.wheels.size(); ++w) {
    if (!reduced_wheel_spin || !can_reduce_wheel(chassis, w)) continue;
    t.reduced[w] = 1;
    t.spin_of_joint[index(t.wheel_joint[w])] = static_cast<int>(w);
    t.spin_of_body[index(t.wheel_body[w])] = static_cast<int>(w);
    t.host[index(t.wheel_body[w])] = t.wheel_carrier[w];
  }
  // The child of a braked joint rides on its parent's host, transitively.
  t.rigid.assign(chassis.joints.size(), 0);
  for (const std::string& name : rigid_joints) {
    const std::size_t j = index(chassis.joint_index(name));
    t.rigid[j] = 1;
    t.host[index(chassis.body_index(chassis.joints[j].child))] =
        chassis.body_index(chassis.joints[j].parent);
  }
  for (std::size_t b = 0; b < body_count; ++b) {
    // The chassis is a tree (validate()), so following hosts ends at a body hosting itself.
    int h = t.host[b];
    while (t.host[index(h)] != h) h = t.host[index(h)];
    t.host[b] = h;
  }
  for (int& carrier : t.wheel_carrier) carrier = t.host[index(carrier)];
  t.parts.assign(body_count, {});
  for (std::size_t b = 0; b < body_count; ++b) {
    if (t.host[b] != static_cast<int>(b)) continue;
    t.parts[b].push_back(static_cast<int>(b));
    for (std::size_t o = 0; o < body_count; ++o) {
      if (o != b && t.host[o] == static_cast<int>(b)) t.parts[b].push_back(static_cast<int>(o));
    }
  }
  return t;
}

std::vector<Matrix3d> reflected_rotor_inertias(const ChassisSpec& chassis,
                                               const RoverTopology& topology) {
  std::vector<Matrix3d> reflected(chassis.bodies.size(), Matrix3d::Zero());
  for (std::size_t j = 0; j < chassis.joints.size(); ++j) {
    const JointSpec& joint = chassis.joints[j];
    if (joint.type != JointType::actuated_revolute || topology.spin_of_joint[j] >= 0 ||
        topology.rigid[j]) {
      continue;
    }
    const std::size_t child = index(chassis.body_index(joint.child));
    const Vector3d axis_body =
        rest_orientation(chassis.bodies[child]).conjugate() * eig(joint.axis).normalized();
    const double j_reflected =
        joint.motor.gear_ratio * joint.motor.gear_ratio * joint.motor.rotor_inertia_kg_m2;
    reflected[child] += j_reflected * axis_body * axis_body.transpose();
  }
  return reflected;
}

double reflected_spin_inertia_kg_m2(const JointSpec& drive) {
  const double ratio = drive.type == JointType::actuated_revolute ? drive.motor.gear_ratio : 0.0;
  return ratio * ratio * drive.motor.rotor_inertia_kg_m2;
}

MassPart combine_mass(const std::vector<MassPart>& parts) {
  MassPart out;
  for (const MassPart& p : parts) {
    out.mass_kg += p.mass_kg;
    out.com_m += p.mass_kg * p.com_m;
  }
  out.com_m /= out.mass_kg;
  for (const MassPart& p : parts) {
    const Vector3d d = p.com_m - out.com_m;
    out.inertia_kg_m2 +=
        p.inertia_kg_m2 + p.mass_kg * (d.squaredNorm() * Matrix3d::Identity() - d * d.transpose());
  }
  return out;
}

AxialSplit split_axial_inertia(const Matrix3d& inertia_kg_m2, const Vector3d& axis) {
  AxialSplit out;
  out.axial_kg_m2 = axis.dot(inertia_kg_m2 * axis);
  out.rest_kg_m2 = inertia_kg_m2 - out.axial_kg_m2 * axis * axis.transpose();
  return out;
}

}  // namespace roverlab::rover
