// The rover model: everything about a rover that depends only on its chassis, its soil, the
// wheel–soil effects and the numerical settings, computed once and immutable (the mjModel /
// pinocchio::Model side; OdeRover in ode_rover.hpp is the per-case data: the ODE world, the
// terrain copy with its rut grid, the controller and spin states, the energy accounts).
// One model is shared by every case of a study, on any number of threads, through
// std::shared_ptr<const RoverModel>; the terrain (slope, obstacles) and the placement are the
// case's.
//
// What it holds: the merged topology (topology.hpp: reduced wheel spin and braked joints,
// which chassis body rides on which ODE body), each body's inertia tensor in body axes with the
// reflected rotor inertia of its actuated joint, its rest orientation, each wheel's geometry
// and the reflected rotor inertia of its spin, the lowest rim point of the start pose, each
// wheel's share of the rover mass (settling damper), the differentials' joints, and the
// Gauss–Legendre rule of the wheel–soil law.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <utility>
#include <vector>

#include "engine/rover/chassis.hpp"
#include "engine/rover/constants.hpp"
#include "engine/rover/topology.hpp"
#include "engine/terramechanics/constants.hpp"
#include "engine/terramechanics/effects.hpp"
#include "engine/terramechanics/quadrature.hpp"
#include "engine/terramechanics/soil.hpp"
#include "engine/terramechanics/wheel.hpp"

namespace roverlab::rover {

/// Numerical and environment settings of a rover model.
struct RoverSettings {
  /// Default step of OdeRover::step() [s], > 0 (see constants.hpp).
  double time_step_s = kDefaultTimeStep_s;
  /// Gravity magnitude [m/s^2], >= 0, along world -z (Earth testbed by default; Mars 3.711).
  double gravity_m_s2 = terramechanics::kStandardGravity_m_s2;
  /// Settling damper as a fraction of critical [-], >= 0 (wheel_contact.hpp); 0 when the
  /// dynamic_contact effect supplies the damping.
  double settling_damping_ratio = kDefaultSettlingDampingRatio;
  /// Gauss–Legendre nodes per contact region of the wheel–soil law, in [2, 64].
  int nodes_per_region = terramechanics::kDefaultNodesPerRegion;
  /// Wheel spin as a reduced coordinate (topology.hpp); false = every wheel is an ODE body on
  /// its drive hinge (the reference model, 2-3 times slower).
  bool reduced_wheel_spin = true;
  /// Actuated steering or walking joints held rigid at their start angle (0) for the whole
  /// life of the world, by name (topology.hpp "Braked joints"): each child is merged into its
  /// parent's ODE body. Empty = every actuated joint is servo-controlled (the reference model).
  std::vector<std::string> rigid_joints;
  /// Largest age [steps] >= 1 of the soil torque's slope in the spin rate before it is
  /// evaluated again (constants.hpp kSpinSlopeMaxAgeSteps; 1 = every step, the reference).
  int spin_slope_max_age_steps = kSpinSlopeMaxAgeSteps;

  /// Every problem, one message per bad field; empty if valid.
  [[nodiscard]] std::vector<std::string> validate() const;
};

/// Per wheel, beyond its WheelSpec.
struct WheelModel {
  /// Radius, width and grousers as the wheel–soil law takes them.
  terramechanics::WheelGeometry geometry{};
  /// Reflected rotor inertia N^2 J_r of its drive about the axle [kg m^2] (part of a reduced
  /// wheel's spin inertia).
  double rotor_spin_inertia_kg_m2 = 0.0;
};

class RoverModel {
 public:
  /// Builds the model. The chassis must pass validate(), the settings too, the soil must suit
  /// every wheel (n > 0, k_c/b + k_phi > 0), and rigid_joints must name actuated steering or
  /// walking joints outside the differentials, each once.
  /// @throws std::invalid_argument listing every problem.
  RoverModel(ChassisSpec chassis, const terramechanics::SoilParameters& soil,
             const terramechanics::EffectSet& effects, RoverSettings settings = {});

  /// Every problem of these inputs, one message each (prefixed "chassis ", "settings.",
  /// "soil"), empty if they make a model.
  [[nodiscard]] static std::vector<std::string> input_errors(
      const ChassisSpec& chassis, const terramechanics::SoilParameters& soil,
      const RoverSettings& settings);

  [[nodiscard]] const ChassisSpec& chassis() const { return chassis_; }
  [[nodiscard]] const terramechanics::SoilParameters& soil() const { return soil_; }
  [[nodiscard]] const terramechanics::EffectSet& effects() const { return effects_; }
  [[nodiscard]] const RoverSettings& settings() const { return settings_; }
  [[nodiscard]] const terramechanics::GaussLegendreRule& rule() const { return rule_; }
  [[nodiscard]] const RoverTopology& topology() const { return topology_; }
  /// Per body: inertia about its COM in body axes with the reflected rotor inertia [kg m^2],
  /// and its rest orientation (body axes -> chassis axes).
  [[nodiscard]] const std::vector<Eigen::Matrix3d>& body_inertias() const { return inertias_; }
  [[nodiscard]] const std::vector<Eigen::Quaterniond>& rest_orientations() const {
    return rest_;
  }
  [[nodiscard]] const std::vector<WheelModel>& wheels() const { return wheels_; }
  /// Lowest rim point of the start pose along chassis z [m] (0 without wheels).
  [[nodiscard]] double lowest_rim_z_m() const { return lowest_rim_z_m_; }
  /// The rover mass over the number of wheels [kg] (0 without wheels).
  [[nodiscard]] double wheel_mass_share_kg() const { return wheel_mass_share_kg_; }
  /// Per differential: the indices of its two joints.
  [[nodiscard]] const std::vector<std::pair<int, int>>& differential_joints() const {
    return differential_joints_;
  }

 private:
  ChassisSpec chassis_;
  terramechanics::SoilParameters soil_;
  terramechanics::EffectSet effects_;
  RoverSettings settings_;
  terramechanics::GaussLegendreRule rule_;
  RoverTopology topology_;
  std::vector<Eigen::Matrix3d> inertias_;
  std::vector<Eigen::Quaterniond> rest_;
  std::vector<WheelModel> wheels_;
  double lowest_rim_z_m_ = 0.0;
  double wheel_mass_share_kg_ = 0.0;
  std::vector<std::pair<int, int>> differential_joints_;
};

}  // namespace roverlab::rover
