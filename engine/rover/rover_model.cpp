// The rover model (see rover_model.hpp): input checks and the once-per-study computations.
#include "engine/rover/rover_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "common/json_fields.hpp"

namespace roverlab::rover {
namespace tm = roverlab::terramechanics;

using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

Vector3d eig(const Vec3& v) { return {v.x, v.y, v.z}; }
std::string text(double value) { return input::format_number(value); }

void rigid_joint_errors(const ChassisSpec& chassis, const RoverSettings& settings,
                        std::vector<std::string>& errors) {
  for (std::size_t k = 0; k < settings.rigid_joints.size(); ++k) {
    const std::string& name = settings.rigid_joints[k];
    const std::string where = "settings.rigid_joints[" + std::to_string(k) + "] \"" + name + "\": ";
    const int j = chassis.joint_index(name);
    if (j < 0) {
      errors.push_back(where + "expected the name of a joint of the chassis, found none");
      continue;
    }
    const JointSpec& joint = chassis.joints[static_cast<std::size_t>(j)];
    if (joint.type != JointType::actuated_revolute || joint.role == JointRole::drive) {
      errors.push_back(where + "expected an actuated steering or walking joint, found a " +
                       std::string(joint.type == JointType::actuated_revolute
                                       ? "drive joint"
                                       : "passive or fixed joint"));
    }
    for (const DifferentialSpec& diff : chassis.differentials) {
      if (diff.joint_a == name || diff.joint_b == name) {
        errors.push_back(where + "expected a joint outside the differentials, found it in one");
      }
    }
    for (std::size_t o = 0; o < k; ++o) {
      if (settings.rigid_joints[o] == name) errors.push_back(where + "listed twice");
    }
  }
}

ChassisSpec checked(ChassisSpec chassis, const tm::SoilParameters& soil,
                    const RoverSettings& settings) {
  const std::vector<std::string> errors = RoverModel::input_errors(chassis, soil, settings);
  if (errors.empty()) return chassis;
  std::string message = "RoverModel: invalid input:";
  for (const std::string& e : errors) message += "\n  " + e;
  throw std::invalid_argument(message);
}

// Lowest rim point in chassis z: centre.z - r |e_z - (e_z . a) a| over the wheels.
double start_pose_lowest_rim_z_m(const ChassisSpec& chassis) {
  if (chassis.wheels.empty()) return 0.0;
  double lowest_m = std::numeric_limits<double>::infinity();
  for (const WheelSpec& wheel : chassis.wheels) {
    const JointSpec& drive =
        chassis.joints[static_cast<std::size_t>(chassis.joint_index(wheel.drive_joint))];
    const Vector3d axle = eig(drive.axis).normalized();
    const Vector3d down_in_plane = Vector3d::UnitZ() - axle.z() * axle;
    lowest_m = std::min(lowest_m, drive.anchor_m.z - wheel.radius_m * down_in_plane.norm());
  }
  return lowest_m;
}

}  // namespace

std::vector<std::string> RoverSettings::validate() const {
  std::vector<std::string> errors;
  if (!(time_step_s > 0.0) || !std::isfinite(time_step_s)) {
    errors.push_back("time_step_s: expected a finite step > 0 s, found " + text(time_step_s));
  }
  if (!(gravity_m_s2 >= 0.0) || !std::isfinite(gravity_m_s2)) {
    errors.push_back("gravity_m_s2: expected a finite value >= 0 m/s^2, found " +
                     text(gravity_m_s2));
  }
  if (!(settling_damping_ratio >= 0.0) || !std::isfinite(settling_damping_ratio)) {
    errors.push_back("settling_damping_ratio: expected a finite fraction >= 0, found " +
                     text(settling_damping_ratio));
  }
  if (spin_slope_max_age_steps < 1) {
    errors.push_back("spin_slope_max_age_steps: expected >= 1, found " +
                     std::to_string(spin_slope_max_age_steps));
  }
  if (nodes_per_region < 2 || nodes_per_region > tm::GaussLegendreRule::kMaxNodes) {
    errors.push_back("nodes_per_region: expected a whole number in [2, " +
                     std::to_string(tm::GaussLegendreRule::kMaxNodes) + "], found " +
                     std::to_string(nodes_per_region));
  }
  return errors;
}

std::vector<std::string> RoverModel::input_errors(const ChassisSpec& chassis,
                                                  const tm::SoilParameters& soil,
                                                  const RoverSettings& settings) {
  std::vector<std::string> errors;
  for (const std::string& e : chassis.validate()) errors.push_back("chassis " + e);
  for (const std::string& e : settings.validate()) errors.push_back("settings." + e);
  if (!(soil.n > 0.0) || !std::isfinite(soil.k_phi) || !std::isfinite(soil.k_c)) {
    errors.push_back("soil: expected n > 0 and finite k_c, k_phi, found n " + text(soil.n));
  }
  for (std::size_t i = 0; i < chassis.wheels.size(); ++i) {
    const double width_m = chassis.wheels[i].width_m;
    if (width_m > 0.0 && !(soil.k_c / width_m + soil.k_phi > 0.0)) {
      errors.push_back("soil with wheel /wheels/" + std::to_string(i) +
                       ": expected k_c/b + k_phi > 0, found " +
                       text(soil.k_c / width_m + soil.k_phi));
    }
  }
  rigid_joint_errors(chassis, settings, errors);
  return errors;
}

RoverModel::RoverModel(ChassisSpec chassis, const tm::SoilParameters& soil,
                       const tm::EffectSet& effects, RoverSettings settings)
    : chassis_(checked(std::move(chassis), soil, settings)),
      soil_(soil),
      effects_(effects),
      settings_(std::move(settings)),
      rule_(settings_.nodes_per_region),
      topology_(merge_topology(chassis_, settings_.reduced_wheel_spin, settings_.rigid_joints)),
      lowest_rim_z_m_(start_pose_lowest_rim_z_m(chassis_)) {
  const std::vector<Matrix3d> reflected = reflected_rotor_inertias(chassis_, topology_);
  for (std::size_t b = 0; b < chassis_.bodies.size(); ++b) {
    rest_.push_back(rest_orientation(chassis_.bodies[b]));
    Matrix3d inertia = inertia_matrix(chassis_.bodies[b].inertia);
    inertia += reflected[b];
    inertias_.push_back(inertia);
  }
  for (std::size_t w = 0; w < chassis_.wheels.size(); ++w) {
    const WheelSpec& spec = chassis_.wheels[w];
    WheelModel wheel;
    wheel.geometry = tm::WheelGeometry{spec.radius_m, spec.width_m, spec.grousers};
    wheel.rotor_spin_inertia_kg_m2 = reflected_spin_inertia_kg_m2(
        chassis_.joints[static_cast<std::size_t>(topology_.wheel_joint[w])]);
    wheels_.push_back(wheel);
  }
  wheel_mass_share_kg_ = chassis_.wheels.empty()
                             ? 0.0
                             : chassis_.total_mass_kg() / static_cast<double>(chassis_.wheels.size());
  for (const DifferentialSpec& diff : chassis_.differentials) {
    differential_joints_.emplace_back(chassis_.joint_index(diff.joint_a),
                                      chassis_.joint_index(diff.joint_b));
  }
}

}  // namespace roverlab::rover
