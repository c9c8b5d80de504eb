// Which chassis bodies share one ODE body, and their combined mass properties: pure functions
// of the chassis (no ODE).
//
// Two shortcuts merge chassis bodies into the ODE body of another:
// - Reduced wheel spin (RoverSettings::reduced_wheel_spin): a wheel body that is a leaf carried
//   by its drive hinge alone, balanced (COM on the axle) and axisymmetric about it
//   (I = I_a a a^T + I_t (E - a a^T)), without hinge stops or a differential, is no ODE body:
//   its mass and its inertia except the spin, I - I_a a a^T, ride on the carrier (the drive
//   joint's parent), and its spin is a reduced coordinate with the inertia I_a + N^2 J_r (wheel
//   axial inertia plus reflected rotor). Euler's equation about a symmetry axis,
//   I_a dOmega/dt = tau_a, is exact for such a rotor (Goldstein, Classical Mechanics, 3rd ed.,
//   §5.5, Euler's equations with I_1 = I_2).
// - Braked joints (RoverSettings::rigid_joints): the child of a braked steering or walking
//   joint rides on its parent's ODE body, transitively (leg, bracket and wheel of an ExoMars
//   corner on the side bogie). ASSUMED self-locking brakes: the rotor does not turn, so such a
//   joint has no reflected rotor inertia.
// An ODE body carrying other bodies has their combined mass properties: m = sum m_i,
// c = sum m_i c_i / m, and about c the parallel-axis (Huygens–Steiner) sum
// I = sum [I_i + m_i (|d_i|^2 E - d_i d_i^T)], d_i = c_i - c (Goldstein, §5.3; ODE's dMassAdd
// and dMassTranslate compute the same).
// Reflected rotor inertia of an actuated joint: N^2 J_r about its axis, a a^T N^2 J_r added to
// the child's tensor (MotorSpec::rotor_inertia_kg_m2).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "engine/rover/chassis.hpp"

namespace roverlab::rover {

/// The merged topology of a chassis: every index is into ChassisSpec's bodies, joints or
/// wheels.
struct RoverTopology {
  /// Per wheel: its body, its drive joint, and the body whose ODE body carries the drive
  /// joint's parent (the carrier after merging).
  std::vector<int> wheel_body;
  std::vector<int> wheel_joint;
  std::vector<int> wheel_carrier;
  /// Per wheel: the spin is a reduced coordinate (1) or the wheel an ODE body (0).
  std::vector<char> reduced;
  /// Per joint: the reduced wheel it drives, or -1.
  std::vector<int> spin_of_joint;
  /// Per body: the reduced wheel it is, or -1.
  std::vector<int> spin_of_body;
  /// Per body: the body whose ODE body carries it (itself for an ODE body of its own).
  std::vector<int> host;
  /// Per joint: braked (RoverSettings::rigid_joints).
  std::vector<char> rigid;
  /// Per body: for an ODE body, the bodies it carries, itself first, the others ascending;
  /// empty for a body carried by another.
  std::vector<std::vector<int>> parts;
};

/// Whether wheel w can be a reduced coordinate: its body a leaf carried by its drive hinge
/// alone (no other joint or wheel on it), no hinge stops, not in a differential, COM on the
/// axle and the axle a principal axis with equal transverse moments, both within
/// kRotorBalanceTolerance. The chassis must pass validate().
[[nodiscard]] bool can_reduce_wheel(const ChassisSpec& chassis, std::size_t w);

/// The merged topology. `rigid_joints` names actuated steering or walking joints outside the
/// differentials, each once (RoverSettings::validate and the OdeRover input checks).
[[nodiscard]] RoverTopology merge_topology(const ChassisSpec& chassis, bool reduced_wheel_spin,
                                           const std::vector<std::string>& rigid_joints);

/// The CAD inertia tensor of a body as a symmetric matrix, body axes [kg m^2].
[[nodiscard]] Eigen::Matrix3d inertia_matrix(const Inertia& inertia);

/// A body's rest orientation (body axes -> chassis axes), normalised.
[[nodiscard]] Eigen::Quaterniond rest_orientation(const BodySpec& body);

/// Per body: the reflected rotor inertia of its actuated parent joint in body axes [kg m^2]
/// (zero for bodies without one, for reduced wheels, whose rotor is part of the spin inertia,
/// and for braked joints).
[[nodiscard]] std::vector<Eigen::Matrix3d> reflected_rotor_inertias(const ChassisSpec& chassis,
                                                                    const RoverTopology& topology);

/// Reflected rotor inertia N^2 J_r of a drive joint about its axle [kg m^2] (0 for a passive
/// or fixed joint).
[[nodiscard]] double reflected_spin_inertia_kg_m2(const JointSpec& drive);

/// One body's mass properties in common axes: mass [kg], COM [m], inertia about the COM
/// [kg m^2].
struct MassPart {
  double mass_kg = 0.0;
  Eigen::Vector3d com_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia_kg_m2 = Eigen::Matrix3d::Zero();
};

/// The combined mass properties of `parts` (see the banner), in their common axes; the parts'
/// masses must sum to > 0.
[[nodiscard]] MassPart combine_mass(const std::vector<MassPart>& parts);

/// The split of an inertia tensor about a unit axis a: the axial moment I_a = a^T I a and the
/// rest I - I_a a a^T (what turns with a reduced wheel's carrier).
struct AxialSplit {
  double axial_kg_m2 = 0.0;
  Eigen::Matrix3d rest_kg_m2 = Eigen::Matrix3d::Zero();
};
[[nodiscard]] AxialSplit split_axial_inertia(const Eigen::Matrix3d& inertia_kg_m2,
                                             const Eigen::Vector3d& axis);

}  // namespace roverlab::rover
