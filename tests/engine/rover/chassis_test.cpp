// Tests of the chassis description (engine/rover/chassis.hpp): validate() reports every
// problem with its JSON Pointer; the JSON reader reports type errors, unknown keys and every
// validate() error of a bad file at once; a good file reads back the built-in design.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "common/input_error.hpp"
#include "common/json_fields.hpp"
#include "engine/rover/builtin_designs.hpp"
#include "engine/rover/chassis.hpp"

namespace roverlab::rover {
namespace {

bool has_error_at(const std::vector<std::string>& errors, const std::string& pointer) {
  return std::any_of(errors.begin(), errors.end(), [&](const std::string& e) {
    return e.rfind(pointer + ": ", 0) == 0;
  });
}
std::string joined(const std::vector<std::string>& errors) {
  std::string all;
  for (const std::string& e : errors) all += e + "\n";
  return all;
}

TEST(ChassisValidate, ReportsEveryErrorWithItsPointer) {
  ChassisSpec c = exoter();
  c.bodies[0].mass_kg = 0.0;                                  // zero mass
  c.bodies[1].mass_kg = -2.0;                                 // negative mass
  c.bodies[2].inertia = {1.0, 1.0, 1.0, 2.0, 0.0, 0.0};       // not positive definite
  c.wheels[2].radius_m = -0.07;                               // negative radius
  c.joints[0].parent = "chassis";                             // unknown body
  c.wheels[3].body = "wheel_nowhere";                         // unknown body
  const int walk = c.joint_index("walk_front_left");
  c.joints[static_cast<std::size_t>(walk)].limits = {0.1, 1.0};  // excludes the start pose
  // Wheel 5 moved onto wheel 4 (rear pair): overlapping.
  const int drive5 = c.joint_index(c.wheels[5].drive_joint);
  const int drive4 = c.joint_index(c.wheels[4].drive_joint);
  c.joints[static_cast<std::size_t>(drive5)].anchor_m =
      c.joints[static_cast<std::size_t>(drive4)].anchor_m;
  c.joints[static_cast<std::size_t>(drive5)].anchor_m.y -= 0.05;

  const std::vector<std::string> errors = c.validate();
  const std::string all = joined(errors);
  EXPECT_TRUE(has_error_at(errors, "/bodies/0/mass_kg")) << all;
  EXPECT_TRUE(has_error_at(errors, "/bodies/1/mass_kg")) << all;
  EXPECT_TRUE(has_error_at(errors, "/bodies/2/inertia")) << all;
  EXPECT_TRUE(has_error_at(errors, "/wheels/2/radius_m")) << all;
  EXPECT_TRUE(has_error_at(errors, "/joints/0/parent")) << all;
  EXPECT_TRUE(has_error_at(errors, "/wheels/3/body")) << all;
  EXPECT_TRUE(has_error_at(errors, "/joints/" + std::to_string(walk) + "/limits/lower_deg"))
      << all;
  EXPECT_TRUE(has_error_at(errors, "/wheels/5")) << all;
  // The messages say what was expected and what was found.
  EXPECT_NE(all.find("expected a number in [0.001, 10000] [kg], found -2"), std::string::npos) << all;
  EXPECT_NE(all.find("found \"chassis\""), std::string::npos) << all;
}

TEST(ChassisValidate, ValidInertiaWithProductsIsAccepted) {
  ChassisSpec c = exoter();
  c.bodies[0].inertia = {2.0, 3.0, 4.0, -0.5, 0.2, 0.1};  // CAD-style products, positive definite
  EXPECT_TRUE(c.validate().empty()) << joined(c.validate());
}

// A two-body chassis file with type errors, an unknown key and semantic errors.
constexpr const char* kBadChassisJson = R"({
  "name": "bad",
  "bodies": [
    {"name": "body", "mass_kg": -1, "inertia": {"xx_kg_m2": 1, "yy_kg_m2": 1, "zz_kg_m2": -1},
     "position_m": [0, 0, 0.3]},
    {"name": "wheel", "mass_kg": "heavy", "inertia": {"xx_kg_m2": 1, "yy_kg_m2": 1, "zz_kg_m2": 1},
     "position_m": [0, 0.2], "colour": "red"}
  ],
  "joints": [
    {"name": "drive", "type": "actuated_revolute", "role": "drive", "parent": "bodyy",
     "child": "wheel", "anchor_m": [0, 0.2, 0.1], "axis": [0, 0, 0],
     "limits": {"lower_deg": 10, "upper_deg": 20}},
    {"name": "weld", "type": "glued", "parent": "body", "child": "wheel"}
  ],
  "wheels": [
    {"name": "w", "body": "wheel", "radius_m": 0, "width_m": 0.1, "drive_joint": "drive"}
  ]
})";

TEST(ChassisJson, BadFileGivesEveryErrorWithItsPointer) {
  const input::Json document = input::parse_json_text(kBadChassisJson, "bad.json");
  try {
    (void)read_chassis(document, "bad.json");
    FAIL() << "expected InputErrors";
  } catch (const input::InputErrors& e) {
    std::vector<std::string> pointers;
    std::string all;
    for (const input::InputError& error : e.errors()) {
      pointers.push_back(error.pointer);
      all += error.format() + "\n";
      EXPECT_EQ(error.file, "bad.json");
    }
    auto has = [&](const std::string& p) {
      return std::find(pointers.begin(), pointers.end(), p) != pointers.end();
    };
    EXPECT_TRUE(has("/bodies/0/mass_kg")) << all;            // negative mass
    EXPECT_TRUE(has("/bodies/0/inertia/zz_kg_m2")) << all;   // a negative moment
    EXPECT_TRUE(has("/bodies/1/mass_kg")) << all;            // a string
    EXPECT_TRUE(has("/bodies/1/position_m")) << all;         // two numbers
    EXPECT_TRUE(has("/bodies/1/colour")) << all;             // unknown key
    EXPECT_TRUE(has("/joints/0/parent")) << all;             // unknown body
    EXPECT_TRUE(has("/joints/0/axis")) << all;               // zero axis
    EXPECT_TRUE(has("/joints/0/limits/lower_deg")) << all;   // excludes the start pose
    EXPECT_TRUE(has("/joints/1/type")) << all;               // unknown type
    EXPECT_TRUE(has("/wheels/0/radius_m")) << all;           // zero radius
    EXPECT_NE(all.find("unknown key \"colour\""), std::string::npos) << all;
  }
}

// The JSON form of a built-in design, written by hand from the structs (no writer yet).
input::Json json_of(const ChassisSpec& c) {
  auto v3 = [](const Vec3& v) { return input::Json::array({v.x, v.y, v.z}); };
  input::Json doc = {{"name", c.name}};
  doc["bodies"] = input::Json::array();
  for (const BodySpec& b : c.bodies) {
    doc["bodies"].push_back({{"name", b.name},
                             {"mass_kg", b.mass_kg},
                             {"com_m", v3(b.com_m)},
                             {"inertia",
                              {{"xx_kg_m2", b.inertia.xx_kg_m2},
                               {"yy_kg_m2", b.inertia.yy_kg_m2},
                               {"zz_kg_m2", b.inertia.zz_kg_m2}}},
                             {"position_m", v3(b.position_m)}});
  }
  doc["joints"] = input::Json::array();
  for (const JointSpec& j : c.joints) {
    input::Json joint = {{"name", j.name},
                         {"type", std::string(to_string(j.type))},
                         {"role", std::string(to_string(j.role))},
                         {"parent", j.parent},
                         {"child", j.child},
                         {"anchor_m", v3(j.anchor_m)},
                         {"axis", v3(j.axis)},
                         {"max_torque_Nm", j.max_torque_Nm}};
    if (std::isfinite(j.limits.lower_rad)) {
      joint["limits"] = {{"lower_deg", j.limits.lower_rad * 180.0 / 3.141592653589793},
                         {"upper_deg", j.limits.upper_rad * 180.0 / 3.141592653589793}};
    }
    doc["joints"].push_back(joint);
  }
  doc["wheels"] = input::Json::array();
  for (const WheelSpec& w : c.wheels) {
    doc["wheels"].push_back({{"name", w.name},
                             {"body", w.body},
                             {"radius_m", w.radius_m},
                             {"width_m", w.width_m},
                             {"drive_joint", w.drive_joint}});
  }
  return doc;
}

TEST(ChassisJson, GoodFileReadsBackTheDesign) {
  const ChassisSpec original = exomars_triple_bogie();
  const ChassisSpec read = read_chassis(json_of(original), "exomars.json");
  ASSERT_EQ(read.bodies.size(), original.bodies.size());
  ASSERT_EQ(read.joints.size(), original.joints.size());
  ASSERT_EQ(read.wheels.size(), original.wheels.size());
  EXPECT_DOUBLE_EQ(read.total_mass_kg(), original.total_mass_kg());
  for (std::size_t i = 0; i < read.joints.size(); ++i) {
    EXPECT_EQ(read.joints[i].type, original.joints[i].type);
    EXPECT_EQ(read.joints[i].role, original.joints[i].role);
    if (std::isfinite(original.joints[i].limits.upper_rad)) {
      EXPECT_NEAR(read.joints[i].limits.upper_rad, original.joints[i].limits.upper_rad, 1e-12);
    } else {
      EXPECT_EQ(read.joints[i].limits.upper_rad, original.joints[i].limits.upper_rad);
    }
  }
}

}  // namespace
}  // namespace roverlab::rover
