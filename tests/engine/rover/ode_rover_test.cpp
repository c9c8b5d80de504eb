// Tests of the rover in ODE (engine/rover/ode_rover.hpp; docs/model.md §5).
//
//  - StaticLoadSharing*: on level, very stiff soil the settled wheel normal forces sum to m g
//    and match the statics of the triple bogie computed by hand from the geometry (below).
//  - SettlesOnSoftSoil: on mit_dry_sand_tuned the rover settles without NaN and each wheel's
//    sinkage matches terramechanics::solve_quasi_static at that wheel's load (cross-check of
//    the dynamic contact against the quasi-static single wheel).
//  - DrivesStraight: commanded wheel speed on level soil for 10 s moves the rover forward with
//    slip in [0, 1).
//  - RecordsSinkageBeyondAxle: a failure is a status with time and body, not a crash.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "engine/rover/builtin_designs.hpp"
#include "engine/rover/ode_rover.hpp"
#include "engine/terramechanics/builtin_soils.hpp"
#include "engine/terramechanics/quadrature.hpp"
#include "engine/terramechanics/quasi_static.hpp"
#include "engine/terrain/obstacle.hpp"
#include "engine/terrain/terrain.hpp"
#include "tests/engine/rover/same_pose.hpp"

namespace roverlab::rover {
namespace {

namespace tm = roverlab::terramechanics;
constexpr double g = tm::kStandardGravity_m_s2;

// Brief tolerances: vertical balance to 0.5 % of m g; per-wheel loads to 2 % of the hand
// calculation (the hand calculation uses the start pose; the settled pose differs by the
// sub-millimetre sinkage and the small backward compaction force at the wheel centres); soft
// soil sinkage to 10 % of the quasi-static wheel at the same load.
constexpr double kVerticalBalanceTolerance = 0.005;
constexpr double kLoadShareTolerance = 0.02;
constexpr double kSinkageTolerance = 0.10;

tm::SoilParameters soft_soil() { return tm::find_builtin_soil("mit_dry_sand_tuned")->parameters; }

// "Very stiff" soil: the tuned MIT sand with k_c = 0 and k_phi = 1e10 N/m^(n+2) (about 3500
// times the sand's), so a 400 N ExoMars wheel sinks ~0.2 mm and the pose stays the start pose.
tm::SoilParameters stiff_soil() {
  tm::SoilParameters soil = soft_soil();
  soil.k_c = 0.0;
  soil.k_phi = 1.0e10;
  return soil;
}

std::string failure_text(const OdeRover& rover) { return rover.state().message; }

// Runs until t_end [s]; returns false on a failure.
bool run_until(OdeRover& rover, double t_end_s) {
  while (rover.time_s() < t_end_s - 1e-12) {
    if (rover.step() != RoverStatus::ok) return false;
  }
  return true;
}

// Mean applied normal force per wheel over the next `seconds` [N] (averages out the slow
// stick-slip creep of the locked wheels at rest).
std::vector<double> mean_normal_forces(OdeRover& rover, double seconds) {
  std::vector<double> sum(rover.chassis().wheels.size(), 0.0);
  long count = 0;
  const double t_end = rover.time_s() + seconds;
  while (rover.time_s() < t_end - 1e-12) {
    if (rover.step() != RoverStatus::ok) return {};
    const RoverState s = rover.state();
    for (std::size_t w = 0; w < sum.size(); ++w) sum[w] += s.wheels[w].applied_normal_force_N;
    ++count;
  }
  for (double& f : sum) f /= static_cast<double>(count);
  return sum;
}

// Hand calculation of the static wheel loads of a triple bogie on level ground.
//
// The six unknowns are the vertical wheel forces N_i at the wheel centres (x_i, y_i) of the
// start pose. The triple bogie is statically determinate: six equations,
//   (1)    sum N_i             = sum m_b g                 (vertical force)
//   (2)    sum N_i y_i         = sum m_b g y_b             (moment about the x axis)
//   (3)    sum N_i x_i         = sum m_b g x_b             (moment about the y axis)
//   (4-6)  for each passive bogie pivot j (anchor p_j, axis a_j), the subtree hanging from it
//          carries no moment about a_j through p_j:
//          sum_{i in j} N_i ((r_i - p_j) x e_z) . a_j = sum_{b in j} m_b g ((r_b - p_j) x e_z) . a_j
//          (side bogies, axis y: the front/middle lever arms about the pivot; rear bogie,
//          axis x: the left/right arms).
// r_b are the body COMs (position + com offset: start orientations are the identity).
std::vector<double> triple_bogie_loads(const ChassisSpec& c) {
  std::map<std::string, std::string> parent_of;
  for (const JointSpec& j : c.joints) parent_of[j.child] = j.parent;
  std::vector<const JointSpec*> pivots;
  for (const JointSpec& j : c.joints) {
    if (j.type == JointType::passive_revolute) pivots.push_back(&j);
  }
  EXPECT_EQ(pivots.size(), 3u);
  EXPECT_EQ(c.wheels.size(), 6u);
  auto in_subtree = [&](std::string body, const std::string& top) {
    for (;;) {
      if (body == top) return true;
      const auto it = parent_of.find(body);
      if (it == parent_of.end()) return false;
      body = it->second;
    }
  };
  auto arm = [](const Eigen::Vector3d& r, const JointSpec& pivot) {
    const Eigen::Vector3d p(pivot.anchor_m.x, pivot.anchor_m.y, pivot.anchor_m.z);
    const Eigen::Vector3d a = Eigen::Vector3d(pivot.axis.x, pivot.axis.y, pivot.axis.z).normalized();
    return (r - p).cross(Eigen::Vector3d::UnitZ()).dot(a);
  };
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> rhs = Eigen::Matrix<double, 6, 1>::Zero();
  for (std::size_t i = 0; i < 6; ++i) {
    const JointSpec& drive = c.joints[static_cast<std::size_t>(c.joint_index(c.wheels[i].drive_joint))];
    const Eigen::Vector3d r(drive.anchor_m.x, drive.anchor_m.y, drive.anchor_m.z);
    A(0, i) = 1.0;
    A(1, i) = r.y();
    A(2, i) = r.x();
    for (std::size_t j = 0; j < 3; ++j) {
      if (in_subtree(c.wheels[i].body, pivots[j]->child)) A(3 + j, i) = arm(r, *pivots[j]);
    }
  }
  for (const BodySpec& b : c.bodies) {
    const Eigen::Vector3d r(b.position_m.x + b.com_m.x, b.position_m.y + b.com_m.y,
                            b.position_m.z + b.com_m.z);
    const double weight_N = b.mass_kg * g;
    rhs(0) += weight_N;
    rhs(1) += weight_N * r.y();
    rhs(2) += weight_N * r.x();
    for (std::size_t j = 0; j < 3; ++j) {
      if (in_subtree(b.name, pivots[j]->child)) rhs(3 + j) += weight_N * arm(r, *pivots[j]);
    }
  }
  const Eigen::Matrix<double, 6, 1> loads = A.colPivHouseholderQr().solve(rhs);
  return {loads.data(), loads.data() + 6};
}

void check_static_load_sharing(const ChassisSpec& chassis, double time_step_s) {
  RoverSettings settings{};
  settings.time_step_s = time_step_s;
  OdeRover rover(chassis, stiff_soil(), tm::EffectSet{}, terrain::Plane{}, settings);
  ASSERT_TRUE(run_until(rover, 2.0)) << failure_text(rover);
  const std::vector<double> loads = mean_normal_forces(rover, 1.0);
  ASSERT_EQ(loads.size(), 6u) << failure_text(rover);
  const std::vector<double> expected = triple_bogie_loads(chassis);
  const double weight_N = chassis.total_mass_kg() * g;
  double sum_N = 0.0;
  for (std::size_t w = 0; w < 6; ++w) {
    sum_N += loads[w];
    EXPECT_NEAR(loads[w], expected[w], kLoadShareTolerance * expected[w])
        << chassis.wheels[w].name;
    std::cout << "  " << chassis.name << " " << chassis.wheels[w].name << ": sim "
              << loads[w] << " N, hand " << expected[w] << " N, sinkage "
              << rover.state().wheels[w].contact.sinkage_m * 1e3 << " mm\n";
  }
  EXPECT_NEAR(sum_N, weight_N, kVerticalBalanceTolerance * weight_N);
}

TEST(OdeRover, StaticLoadSharingExoter) { check_static_load_sharing(exoter(), 2.5e-4); }
TEST(OdeRover, StaticLoadSharingExomars) {
  check_static_load_sharing(exomars_triple_bogie(), 5.0e-4);
}

TEST(OdeRover, SettlesOnSoftSoilAtTheQuasiStaticSinkage) {
  const ChassisSpec chassis = exomars_triple_bogie();
  const tm::SoilParameters soil = soft_soil();
  OdeRover rover(chassis, soil, tm::EffectSet{}, terrain::Plane{});
  ASSERT_TRUE(run_until(rover, 3.0)) << failure_text(rover);
  const std::vector<double> loads = mean_normal_forces(rover, 0.5);
  ASSERT_EQ(loads.size(), 6u) << failure_text(rover);
  const RoverState s = rover.state();
  const tm::GaussLegendreRule rule(tm::kDefaultNodesPerRegion);
  for (std::size_t w = 0; w < 6; ++w) {
    const WheelSpec& spec = chassis.wheels[w];
    const tm::QuasiStaticResult qs = tm::solve_quasi_static(
        tm::WheelGeometry{spec.radius_m, spec.width_m, spec.grousers}, soil, tm::EffectSet{},
        0.0, 0.0, loads[w], tm::SoilMemory{}, rule);
    ASSERT_EQ(qs.status, tm::QuasiStaticStatus::ok);
    const double z = s.wheels[w].contact.sinkage_m;
    EXPECT_TRUE(std::isfinite(z));
    EXPECT_NEAR(z, qs.sinkage_m, kSinkageTolerance * qs.sinkage_m) << spec.name;
    std::cout << "  " << spec.name << ": load " << loads[w] << " N, sinkage "
              << z * 1e3 << " mm, quasi-static " << qs.sinkage_m * 1e3 << " mm\n";
  }
}

TEST(OdeRover, DrivesStraightWithSlipInZeroOne) {
  // Smooth ExoMars-size wheels cannot pull on the tuned MIT sand (quasi-static DP < 0 at every
  // slip at 400 N: the adhesion limit 0.35 caps the thrust below the compaction resistance of a
  // 36 mm rut). The sand was tuned on the paper's 18-grouser wheel, so the test drives on
  // 18 grousers of 10 mm (tread ratio 0.15, assumed) with the grousers effect on.
  ChassisSpec chassis = exomars_triple_bogie();
  for (WheelSpec& w : chassis.wheels) w.grousers = {18, 0.01, 0.15};
  tm::EffectSet effects{};
  effects.grousers.enabled = true;
  OdeRover rover(chassis, soft_soil(), effects, terrain::Plane{});
  ASSERT_TRUE(run_until(rover, 1.0)) << failure_text(rover);  // settle first
  const double start_x_m = rover.state().bodies[0].com_position_m.x;
  // 0.05 m/s rim speed (ExoMars-class rovers drive at a few cm/s).
  const double rim_speed_m_s = 0.05;
  rover.set_role_velocity(JointRole::drive, rim_speed_m_s / chassis.wheels[0].radius_m);
  ASSERT_TRUE(run_until(rover, 11.0)) << failure_text(rover);
  const RoverState s = rover.state();
  const double travelled_m = s.bodies[0].com_position_m.x - start_x_m;
  EXPECT_GT(travelled_m, 0.0);
  EXPECT_LT(travelled_m, rim_speed_m_s * 10.0 * (1.0 + 1e-6));  // no more than the rim moved
  EXPECT_LT(std::abs(s.bodies[0].com_position_m.y), 0.01);       // straight (symmetric rover)
  for (const WheelState& w : s.wheels) {
    EXPECT_GE(w.contact.slip, 0.0) << w.name;
    EXPECT_LT(w.contact.slip, 1.0) << w.name;
    std::cout << "  " << w.name << ": slip " << w.contact.slip << ", DP "
              << w.forces.drawbar_pull_N << " N, sinkage " << w.contact.sinkage_m * 1e3 << " mm\n";
  }
  std::cout << "  travelled " << travelled_m << " m in 10 s\n";
}

TEST(OdeRover, RecordsSinkageBeyondAxleAsAStatus) {
  tm::SoilParameters mud = soft_soil();
  mud.k_c = 0.0;
  mud.k_phi *= 1e-5;  // far too soft for 240 kg
  OdeRover rover(exomars_triple_bogie(), mud, tm::EffectSet{}, terrain::Plane{});
  EXPECT_FALSE(run_until(rover, 5.0));
  const RoverState s = rover.state();
  EXPECT_EQ(s.status, RoverStatus::sinkage_beyond_axle);
  EXPECT_NE(s.message.find("body 'wheel_"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("at t = "), std::string::npos) << s.message;
  EXPECT_EQ(rover.step(), RoverStatus::sinkage_beyond_axle);  // stepping after a failure: no-op
}

TEST(OdeRover, RejectsAnInvalidChassis) {
  ChassisSpec bad = exoter();
  bad.wheels[0].radius_m = 0.0;
  EXPECT_THROW(OdeRover(bad, soft_soil(), tm::EffectSet{}, terrain::Plane{}), std::invalid_argument);
}

// Reduced wheel spin (ode_rover.hpp): the same rover with every wheel an ODE body on its drive
// hinge (reduced_wheel_spin = false, the reference) and with the spins as reduced coordinates.
// At t = 0 both report the same body poses (the synthesised wheel and carrier states); after
// 10 s of driving on soft soil the travel, the slips and the motor work agree to 1 % (the
// models differ by the neglected gyroscopic coupling and the implicit soil torque).
RoverSettings with_reduced_spin(bool reduced) {
  RoverSettings settings{};
  settings.reduced_wheel_spin = reduced;
  return settings;
}

TEST(OdeRover, ReducedSpinReportsTheFullModelsStartPose) {
  const ChassisSpec chassis = exomars_triple_bogie();
  const OdeRover full(chassis, soft_soil(), tm::EffectSet{}, terrain::Plane{}, with_reduced_spin(false));
  const OdeRover reduced(chassis, soft_soil(), tm::EffectSet{}, terrain::Plane{}, with_reduced_spin(true));
  expect_same_pose(full, reduced);
}

TEST(OdeRover, ReducedSpinDrivesLikeTheFullModel) {
  ChassisSpec chassis = exomars_triple_bogie();
  for (WheelSpec& w : chassis.wheels) w.grousers = {18, 0.01, 0.15};
  tm::EffectSet effects{};
  effects.grousers.enabled = true;
  struct Outcome {
    double travelled_m, work_J;
    std::vector<double> slips, rates;
  };
  auto drive = [&](bool reduced) {
    OdeRover rover(chassis, soft_soil(), effects, terrain::Plane{}, with_reduced_spin(reduced));
    EXPECT_TRUE(run_until(rover, 1.0)) << failure_text(rover);
    const double start_x_m = rover.state().bodies[0].com_position_m.x;
    rover.set_role_velocity(JointRole::drive, 0.05 / chassis.wheels[0].radius_m);
    EXPECT_TRUE(run_until(rover, 11.0)) << failure_text(rover);
    const RoverState s = rover.state();
    Outcome out{s.bodies[0].com_position_m.x - start_x_m, s.shaft_work_J, {}, {}};
    for (const WheelState& w : s.wheels) out.slips.push_back(w.contact.slip);
    for (const WheelSpec& w : chassis.wheels) {
      out.rates.push_back(rover.joint_rate_rad_s(chassis.joint_index(w.drive_joint)));
    }
    return out;
  };
  const Outcome full = drive(false);
  const Outcome reduced = drive(true);
  std::cout << "  travelled: full " << full.travelled_m << " m, reduced " << reduced.travelled_m
            << " m; shaft work: full " << full.work_J << " J, reduced " << reduced.work_J << " J\n";
  EXPECT_NEAR(reduced.travelled_m, full.travelled_m, 0.01 * full.travelled_m);
  EXPECT_NEAR(reduced.work_J, full.work_J, 0.01 * full.work_J);
  for (std::size_t w = 0; w < full.slips.size(); ++w) {
    EXPECT_NEAR(reduced.slips[w], full.slips[w], 0.01 * full.slips[w]) << chassis.wheels[w].name;
    EXPECT_NEAR(reduced.rates[w], full.rates[w], 0.01 * std::abs(full.rates[w]))
        << chassis.wheels[w].name;
  }
}

// Rigid obstacles with reduced wheels: the cylinder sits on the carrier and the contact carries
// the rim's surface velocity (dContactMotion1), so a rover still climbs a step. ExoTeR on ES-3
// sand (shear modulus 4.2 mm, as studies use it; it drives at 5 % slip there) meets a 1.5 cm
// step (0.21 r) 5 cm ahead of its front wheels and drives 10 s at 5 cm/s: both models end
// with the front wheel on top of the step and the body's travel within 5 % of each other.
TEST(OdeRover, ReducedSpinClimbsAStepLikeTheFullModel) {
  const ChassisSpec chassis = exoter();
  tm::SoilParameters firm = tm::find_builtin_soil("es3_sand")->parameters;
  firm.shear_modulus_m = 0.0042;
  firm.lateral_shear_modulus_m = 0.0042;
  const double front_x_m = 0.28 + 0.07 + 0.05;
  terrain::TerrainFeatures features{};
  features.obstacles = {terrain::step_obstacle(front_x_m, 0.015)};
  const terrain::Terrain ground(terrain::Plane{}, features);
  auto climb = [&](bool reduced) {
    OdeRover rover(chassis, firm, tm::EffectSet{}, ground, with_reduced_spin(reduced));
    EXPECT_TRUE(run_until(rover, 0.5)) << failure_text(rover);
    const double start_x_m = rover.state().bodies[0].com_position_m.x;
    rover.set_role_velocity(JointRole::drive, 0.05 / chassis.wheels[0].radius_m);
    int contacts = 0;
    while (rover.time_s() < 10.5 - 1e-12) {
      if (rover.step() != RoverStatus::ok) break;
      for (const WheelState& w : rover.state().wheels) contacts += w.obstacle_contacts;
    }
    EXPECT_EQ(rover.status(), RoverStatus::ok) << failure_text(rover);
    EXPECT_GT(contacts, 0);
    const RoverState s = rover.state();
    return std::pair<double, double>{s.bodies[0].com_position_m.x - start_x_m,
                                     s.wheels[0].centre_m.z};
  };
  const auto [full_m, full_z] = climb(false);
  const auto [reduced_m, reduced_z] = climb(true);
  std::cout << "  step climb: travel full " << full_m << " m, reduced " << reduced_m
            << " m; front-left centre z full " << full_z << " m, reduced " << reduced_z << " m\n";
  EXPECT_GT(full_z, 0.07 + 0.01);
  EXPECT_GT(reduced_z, 0.07 + 0.01);
  EXPECT_NEAR(reduced_m, full_m, 0.05 * full_m);
}

}  // namespace
}  // namespace roverlab::rover
