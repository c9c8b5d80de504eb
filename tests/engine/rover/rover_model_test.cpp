// Tests of the model/data split (engine/rover/rover_model.hpp): cases of one shared model step
// exactly like rovers built on their own (bit for bit, here on two slopes and on two threads at
// once), the model refuses bad inputs with every problem listed, and it holds the merged
// topology it was asked for.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "engine/rover/builtin_designs.hpp"
#include "engine/rover/ode_rover.hpp"
#include "engine/rover/rover_model.hpp"
#include "engine/terramechanics/builtin_soils.hpp"

namespace roverlab::rover {
namespace {

namespace tm = roverlab::terramechanics;

tm::SoilParameters sand() { return tm::find_builtin_soil("mit_dry_sand_tuned")->parameters; }

RoverSettings braked_idle_joints(const ChassisSpec& chassis) {
  RoverSettings s;
  for (const JointSpec& j : chassis.joints) {
    if (j.type == JointType::actuated_revolute && j.role != JointRole::drive) s.rigid_joints.push_back(j.name);
  }
  return s;
}

// 0.3 s of driving at 0.2 rad/s; the state's doubles in a flat list.
std::vector<double> drive(OdeRover& rover) {
  rover.set_role_velocity(JointRole::drive, 0.2);
  for (int k = 0; k < 150; ++k) {
    if (rover.step() != RoverStatus::ok) return {};
  }
  const RoverState s = rover.state();
  std::vector<double> out{s.electrical_energy_J, s.shaft_work_J};
  for (const BodyState& b : s.bodies) {
    out.insert(out.end(), {b.com_position_m.x, b.com_position_m.y, b.com_position_m.z,
                           b.orientation.w, b.orientation.x, b.orientation.y, b.orientation.z});
  }
  for (const WheelState& w : s.wheels) {
    out.insert(out.end(), {w.contact.sinkage_m, w.contact.slip, w.forces.drawbar_pull_N});
  }
  return out;
}

TEST(RoverModel, SharedCasesAreBitIdenticalToOwnModels) {
  const ChassisSpec chassis = exomars_triple_bogie();
  const RoverSettings settings = braked_idle_joints(chassis);
  const auto model = std::make_shared<const RoverModel>(chassis, sand(), tm::EffectSet{}, settings);
  for (const double slope_deg : {0.0, 12.0}) {
    const terrain::Plane plane{slope_deg * std::numbers::pi / 180.0, 0.0};
    OdeRover shared(model, plane);
    OdeRover own(chassis, sand(), tm::EffectSet{}, plane, settings);
    const std::vector<double> a = drive(shared);
    const std::vector<double> b = drive(own);
    ASSERT_FALSE(a.empty());
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]) << "slope " << slope_deg << " value " << i;
  }
}

TEST(RoverModel, CasesOnTwoThreadsShareOneModel) {
  const ChassisSpec chassis = exoter();
  const auto model = std::make_shared<const RoverModel>(chassis, sand(), tm::EffectSet{}, braked_idle_joints(chassis));
  std::vector<double> serial;
  {
    OdeRover rover(model, terrain::Plane{0.1, 0.0});
    serial = drive(rover);
  }
  ASSERT_FALSE(serial.empty());
  std::vector<double> a;
  std::vector<double> b;
  std::thread ta([&] { OdeRover rover(model, terrain::Plane{0.1, 0.0}); a = drive(rover); });
  std::thread tb([&] { OdeRover rover(model, terrain::Plane{0.1, 0.0}); b = drive(rover); });
  ta.join();
  tb.join();
  EXPECT_EQ(a, serial);
  EXPECT_EQ(b, serial);
  EXPECT_EQ(model.use_count(), 1);  // the worlds released it
}

TEST(RoverModel, ListsEveryBadInput) {
  ChassisSpec chassis = exoter();
  chassis.bodies[0].mass_kg = -1.0;
  RoverSettings settings;
  settings.time_step_s = 0.0;
  settings.rigid_joints = {"no_such_joint"};
  tm::SoilParameters soil = sand();
  soil.n = 0.0;
  try {
    const RoverModel model(chassis, soil, tm::EffectSet{}, settings);
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("chassis /bodies/0/mass_kg"), std::string::npos) << what;
    EXPECT_NE(what.find("settings.time_step_s"), std::string::npos) << what;
    EXPECT_NE(what.find("soil: expected n > 0"), std::string::npos) << what;
    EXPECT_NE(what.find("no_such_joint"), std::string::npos) << what;
  }
  EXPECT_THROW(OdeRover(nullptr, terrain::Plane{}), std::invalid_argument);
}

TEST(RoverModel, HoldsTheRequestedTopology) {
  const ChassisSpec chassis = exomars_triple_bogie();
  const RoverModel braked(chassis, sand(), tm::EffectSet{}, braked_idle_joints(chassis));
  const RoverModel servo(chassis, sand(), tm::EffectSet{});
  int braked_bodies = 0;
  int servo_bodies = 0;
  for (std::size_t b = 0; b < chassis.bodies.size(); ++b) {
    braked_bodies += braked.topology().parts[b].empty() ? 0 : 1;
    servo_bodies += servo.topology().parts[b].empty() ? 0 : 1;
  }
  EXPECT_LT(braked_bodies, servo_bodies);
  EXPECT_EQ(servo_bodies, static_cast<int>(chassis.bodies.size() - chassis.wheels.size()));
  EXPECT_NEAR(braked.wheel_mass_share_kg() * static_cast<double>(chassis.wheels.size()),
              chassis.total_mass_kg(), 1.0e-12 * chassis.total_mass_kg());
}

}  // namespace
}  // namespace roverlab::rover
