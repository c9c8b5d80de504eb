// Tests of the rover study types of studies/rover/rover_studies.hpp (max_slope, obstacle,
// traverse, point_turn, cross_hill), each on ExoTeR with short runs:
//  - Traverse: travel = mean speed x time, speed = rim speed x (1 - travel slip), energy per
//    metre = electrical energy / travel, electrical >= shaft work.
//  - PointTurn: the rover yaws the commanded way at a rate near the commanded one, its centre
//    of mass stays within a few cm; the opposite rate yaws the other way.
//  - CrossHill: downhill drift grows with the slope, the tip-over margin shrinks, and on the
//    level the margin is atan(half track / COM height) to within the sinkage.
//  - MaxSlope: the bracket brackets the result, the bracket is within the tolerance, and a
//    stiffer soil (higher friction angle) gives a larger maximum slope.
//  - Obstacle: a step is surmounted up to some height > 0 and not up to the upper bound; the
//    result lies in its bracket.
//  - BadInputs: study-specific keys give their pointers; the resolved document parses back.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <numbers>
#include <string>

#include "engine/rover/builtin_designs.hpp"
#include "studies/rover/rover_studies.hpp"
#include "studies/study.hpp"
#include "tests/support/study_errors.hpp"

namespace roverlab::studies {
namespace {

using input::Json;

Json soil() {
  return Json{{"base", "es3_sand"}, {"shear_modulus_m", 0.0042}, {"lateral_shear_modulus_m", 0.0042}};
}

Json base(const std::string& type) {
  return Json{{"study", type},          {"rover", "exoter"},   {"soil", soil()},
              {"drive", {{"speed_m_s", 0.05}}}, {"duration_s", 4.0}, {"settle_time_s", 0.5}};
}

struct Ran {
  std::unique_ptr<Study> study;
  CaseOutcome outcome;
  double operator[](const std::string& name) const {
    const auto* s = dynamic_cast<const RoverStudy*>(study.get());
    return outcome.metrics.at(s->metric_index(name));
  }
};

Ran run(const Json& doc, std::size_t i = 0) {
  Ran r;
  r.study = parse_study(doc, "test.json");
  r.outcome = r.study->run_case(i);
  EXPECT_EQ(r.outcome.status, CaseStatus::ok) << r.outcome.message;
  return r;
}

TEST(RoverStudies, TraverseKinematicsAndEnergy) {
  const Ran r = run(base("traverse"));
  std::cout << "[traverse] speed " << r["mean_speed_m_s"] << " m/s (" << r["speed_m_h"]
            << " m/h), slip " << r["travel_slip"] << ", " << r["electrical_energy_per_metre_J_m"]
            << " J/m\n";
  EXPECT_NEAR(r["heading_travel_m"], r["mean_speed_m_s"] * 4.0, 1e-12);
  EXPECT_NEAR(r["speed_m_h"], 3600.0 * r["mean_speed_m_s"], 1e-9);
  EXPECT_NEAR(r["last_half_speed_m_s"], 0.05 * (1.0 - r["travel_slip"]), 1e-12);
  EXPECT_GT(r["travel_slip"], 0.0);
  EXPECT_LT(r["travel_slip"], 0.2);
  EXPECT_NEAR(r["electrical_energy_per_metre_J_m"], r["electrical_energy_J"] / r["heading_travel_m"],
              1e-9);
  EXPECT_GE(r["electrical_energy_J"], r["shaft_work_J"]);
  EXPECT_EQ(r["success"], 1.0);
}

TEST(RoverStudies, PointTurnYawsTheCommandedWay) {
  for (const double rate : {10.0, -10.0}) {
    Json doc = base("point_turn");
    doc.erase("drive");
    doc["yaw_rate_deg_s"] = rate;
    doc["effects"] = {{"lateral", Json::object()}};
    const Ran r = run(doc);
    std::cout << "[point turn " << rate << " deg/s] yaw " << r["yaw_change_deg"] << " deg, ratio "
              << r["yaw_rate_ratio"] << ", drift " << r["com_drift_m"] << " m\n";
    EXPECT_GT(r["yaw_change_deg"] * rate, 0.0);
    EXPECT_GT(r["yaw_rate_ratio"], 0.7);
    EXPECT_LT(r["yaw_rate_ratio"], 1.1);
    EXPECT_LT(r["com_drift_m"], 0.05);
  }
}

TEST(RoverStudies, CrossHillDriftGrowsAndMarginShrinks) {
  Json doc = base("cross_hill");
  doc["slope_deg"] = Json::array({0.0, 10.0, 20.0});
  doc["effects"] = {{"lateral", Json::object()}};
  const auto study = parse_study(doc, "test.json");
  const auto* s = dynamic_cast<const RoverStudy*>(study.get());
  ASSERT_NE(s, nullptr);
  ASSERT_EQ(study->case_count(), 3u);
  std::vector<double> drift, margin;
  for (std::size_t i = 0; i < 3; ++i) {
    const CaseOutcome o = study->run_case(i);
    ASSERT_EQ(o.status, CaseStatus::ok) << o.message;
    drift.push_back(o.metrics.at(s->metric_index("downhill_drift_m")));
    margin.push_back(o.metrics.at(s->metric_index("min_tipover_margin_deg")));
    std::cout << "[cross hill " << 10 * i << " deg] drift " << drift.back() << " m, margin "
              << margin.back() << " deg\n";
  }
  EXPECT_NEAR(drift[0], 0.0, 1e-3);
  EXPECT_GT(drift[1], drift[0]);
  EXPECT_GT(drift[2], drift[1]);
  EXPECT_LT(margin[1], margin[0]);
  EXPECT_LT(margin[2], margin[1]);
  // Level: the force-angle margin of the side edge is atan(half track / COM height above the
  // contact points); ExoTeR's track is 0.61 m and its COM ~0.22 m above the ground.
  EXPECT_GT(margin[0], 40.0);
  EXPECT_LT(margin[0], 60.0);
}

TEST(RoverStudies, MaxSlopeBracketAndSoilOrder) {
  Json doc = base("max_slope");
  doc["tolerance_deg"] = 1.0;
  doc["max_deg"] = 32.0;
  const Ran a = run(doc);
  Json firm = doc;
  firm["soil"]["friction_angle_deg"] = 38.0;
  const Ran b = run(firm);
  std::cout << "[max slope] phi 32: " << a["max_slope_deg"] << " deg [" << a["bracket_low_deg"]
            << ", " << a["bracket_high_deg"] << "], phi 38: " << b["max_slope_deg"] << " deg, runs "
            << a["runs"] << "\n";
  for (const Ran* r : {&a, &b}) {
    EXPECT_LE((*r)["bracket_low_deg"], (*r)["max_slope_deg"]);
    EXPECT_GE((*r)["bracket_high_deg"], (*r)["max_slope_deg"]);
    EXPECT_LE((*r)["bracket_high_deg"] - (*r)["bracket_low_deg"], 1.0 + 1e-12);
  }
  EXPECT_GT(a["max_slope_deg"], 5.0);
  EXPECT_GT(b["max_slope_deg"], a["max_slope_deg"]);
}

TEST(RoverStudies, ObstacleBracket) {
  Json doc = base("obstacle");
  doc["duration_s"] = 25.0;
  doc["tolerance_m"] = 0.01;
  const Ran r = run(doc);
  std::cout << "[obstacle] surmounted " << r["max_step_height_m"] << " m, failed at "
            << r["failed_step_height_m"] << " m (" << r["step_over_wheel_radius"]
            << " wheel radii), " << r["runs"] << " runs\n";
  EXPECT_GT(r["max_step_height_m"], 0.02);
  EXPECT_LT(r["max_step_height_m"], 0.14);
  EXPECT_LE(r["failed_step_height_m"] - r["max_step_height_m"], 0.01 + 1e-12);
  EXPECT_GT(r["max_com_rise_m"], 0.5 * r["max_step_height_m"]);
}

TEST(RoverStudies, BadInputsGivePointersAndResolvedParsesBack) {
  auto message_of = [](const Json& doc) { return test::study_errors(doc); };
  Json a = base("max_slope");
  a["tolerance_deg"] = 0.0;
  EXPECT_NE(message_of(a).find("bad.json: /tolerance_deg: expected"), std::string::npos);
  Json b = base("point_turn");
  b.erase("drive");
  b["yaw_rate_deg_s"] = 0.0;
  EXPECT_NE(message_of(b).find("/yaw_rate_deg_s"), std::string::npos);
  Json c = base("cross_hill");
  c["effects"] = {{"lateral", Json::object()}};
  EXPECT_NE(message_of(c).find("/slope_deg"), std::string::npos);  // required
  Json d = base("obstacle");
  d["heading_deg"] = 30.0;  // not a key of the obstacle study
  EXPECT_NE(message_of(d).find("/heading_deg"), std::string::npos);
  // An obstacle run too short for the rear wheels to reach the step, a drive slower than the
  // static-friction threshold, a point turn as a traverse's locomotion.
  EXPECT_NE(message_of(base("obstacle")).find("bad.json: /duration_s: expected a run long enough"),
            std::string::npos);
  Json slow = base("traverse");
  slow["drive"] = {{"speed_m_s", 0.005}};
  EXPECT_NE(message_of(slow).find("/drive: expected a rim speed >= 0.01 m/s"), std::string::npos);
  Json turn = base("traverse");
  turn["locomotion"] = {{"point_turn", {{"yaw_rate_deg_s", 10.0}}}};
  EXPECT_NE(message_of(turn).find("/locomotion: expected \"drive\" or a gait"), std::string::npos);
  Json e = base("traverse");
  e["locomotion"] = "exomars_table1";
  e["rover"] = "rocker_bogie";
  EXPECT_NE(message_of(e).find("/locomotion"), std::string::npos);
  for (const char* type : {"max_slope", "obstacle", "traverse", "point_turn", "cross_hill"}) {
    Json doc = base(type);
    if (std::string(type) == "point_turn") doc.erase("drive");
    if (std::string(type) == "obstacle") doc["duration_s"] = 25.0;
    if (std::string(type) == "cross_hill") {
      doc["slope_deg"] = Json::array({5.0});
      doc["effects"] = {{"lateral", Json::object()}};
    }
    const auto study = parse_study(doc, "test.json");
    Json resolved = study->resolved();
    for (const char* extra : {"rover_design", "soil_name", "locomotion_name"}) resolved.erase(extra);
    const auto again = parse_study(resolved, "resolved.json");
    Json twice = again->resolved();
    Json once = study->resolved();
    once.erase("soil_name");
    twice.erase("soil_name");
    EXPECT_EQ(twice, once) << type;
    EXPECT_EQ(study->type(), type);
  }
}

TEST(RoverStudies, OnlyCrossHillHasASlopeColumn) {
  // max_slope searches the slope and obstacle, traverse, point_turn run on the level: a
  // slope_deg column would be a constant 0 there.
  for (const char* type : {"max_slope", "obstacle", "traverse", "point_turn", "cross_hill"}) {
    SCOPED_TRACE(type);
    Json doc = base(type);
    if (std::string(type) == "point_turn") doc.erase("drive");
    if (std::string(type) == "obstacle") doc["duration_s"] = 25.0;
    if (std::string(type) == "cross_hill") {
      doc["slope_deg"] = Json::array({5.0, 7.5});
      doc["effects"] = {{"lateral", Json::object()}};
    }
    const auto study = parse_study(doc, "test.json");
    const bool sloped = std::string(type) == "cross_hill";
    std::vector<std::string> parameters;
    for (const ColumnInfo& c : study->parameter_columns()) parameters.push_back(c.name);
    const std::vector<std::string> level = {"heading_deg", "rim_speed_m_s", "duration_s"};
    std::vector<std::string> expected = level;
    if (sloped) expected.insert(expected.begin(), "slope_deg");
    EXPECT_EQ(parameters, expected);
    bool csv_slope = false;
    for (const CsvColumn& c : study->csv_columns()) {
      csv_slope = csv_slope || c.header == "slope_deg";
      if (c.source == CsvColumn::Source::parameter) {
        EXPECT_LT(c.index, parameters.size());
      }
    }
    EXPECT_EQ(csv_slope, sloped);
    const std::size_t last = study->case_count() - 1;
    ASSERT_EQ(study->case_parameters(last).size(), parameters.size());
    if (sloped) {
      EXPECT_DOUBLE_EQ(study->case_parameters(last)[0], 7.5);  // via radians
    }
    EXPECT_EQ(study->case_parameters(last)[sloped ? 3 : 2], doc["duration_s"].get<double>());
  }
}

}  // namespace
}  // namespace roverlab::studies
