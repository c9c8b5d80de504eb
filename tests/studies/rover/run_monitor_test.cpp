// RunMonitor (studies/rover/rover_run.hpp) on synthetic steps, without a simulation: a rover of
// four wheels on level ground whose centre of mass advances at a constant speed gives the
// travel, speeds, slips, sinkages, soil work and slip-limited share the setup implies, and the
// force-angle margin of its rectangle (atan(half width / COM height), Papadopoulos & Rey 1996);
// a yaw turn is unwrapped; wheels lifting after the rover stood on all four count as tipping
// (margin 0); a gait's nominal travel is its planned advance; the point turn has no slip.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "studies/rover/rover_run.hpp"

namespace roverlab::studies {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// Sums of a hundred steps of exactly representable-ish values: round-off only.
constexpr double kRoundoff = 1e-12;

constexpr double kTimeStep_s = 0.01;
constexpr long kSteps = 100;
constexpr double kSpeed_m_s = 0.05;     // COM advance along x
constexpr double kRimSpeed_m_s = 0.1;   // omega r of every wheel
constexpr double kRadius_m = 0.1;
constexpr double kComHeight_m = 0.3;    // above the contact points
constexpr double kHalfLength_m = 0.5;   // wheel centres at x = +-0.5, y = +-0.4
constexpr double kHalfWidth_m = 0.4;
constexpr double kSoilPower_W = -2.0;   // each wheel, every step

RunMonitorSetup level_setup() {
  RunMonitorSetup setup;
  setup.wheel_radii_m.assign(4, kRadius_m);
  setup.time_step_s = kTimeStep_s;
  setup.run_steps = kSteps;
  setup.rim_speed_m_s = kRimSpeed_m_s;
  return setup;
}

struct Synthetic {
  std::vector<rover::WheelState> wheels = std::vector<rover::WheelState>(4);
  Vector3d com = Vector3d(0.0, 0.0, kComHeight_m);
};

// The state after step k: COM at x = v (k + 1) dt; wheels under the corners, in contact,
// sinkage 1 cm in the first half and 2 cm in the last, slip 0.5, wheel 0 slip-limited.
Synthetic state_after(long k) {
  Synthetic s;
  const double x = kSpeed_m_s * static_cast<double>(k + 1) * kTimeStep_s;
  s.com = Vector3d(x, 0.0, kComHeight_m);
  const double corners[4][2] = {{1, 1}, {1, -1}, {-1, -1}, {-1, 1}};
  for (std::size_t w = 0; w < 4; ++w) {
    rover::WheelState& ws = s.wheels[w];
    ws.centre_m = {x + corners[w][0] * kHalfLength_m, corners[w][1] * kHalfWidth_m, kRadius_m};
    ws.in_contact = true;
    ws.contact.sinkage_m = k < kSteps / 2 ? 0.01 : 0.02;
    ws.angular_speed_rad_s = kRimSpeed_m_s / kRadius_m;
    ws.carrier_speed_m_s = kSpeed_m_s;
    ws.soil_power_W = kSoilPower_W;
    ws.slip_limited = w == 0;
  }
  return s;
}

Matrix3d yawed(double yaw_rad) {
  return Eigen::AngleAxisd(yaw_rad, Vector3d::UnitZ()).toRotationMatrix();
}

void feed(RunMonitor& monitor, long k, const Synthetic& s, const Matrix3d& axes,
          double planned_m = 0.0) {
  const Matrix3d* given = monitor.attitude_due(k) ? &axes : nullptr;
  monitor.sample(k, planned_m, s.com,
                 [&](std::size_t w) -> const rover::WheelState& { return s.wheels[w]; }, given);
}

TEST(RunMonitor, SteadyDriveOnLevelGroundGivesTheImpliedMetrics) {
  const terrain::Terrain ground;
  RunMonitor monitor(level_setup(), ground, Vector3d(0.0, 0.0, kComHeight_m), Matrix3d::Identity());
  for (long k = 0; k < kSteps; ++k) feed(monitor, k, state_after(k), Matrix3d::Identity());
  const RunMetrics m = monitor.finish(state_after(kSteps - 1).com);
  const double run_time_s = kSteps * kTimeStep_s;
  EXPECT_NEAR(m.run_time_s, run_time_s, kRoundoff);
  EXPECT_NEAR(m.heading_travel_m, kSpeed_m_s * run_time_s, kRoundoff);
  EXPECT_NEAR(m.progress_m, kSpeed_m_s * run_time_s, kRoundoff);
  EXPECT_NEAR(m.lateral_drift_m, 0.0, kRoundoff);
  EXPECT_NEAR(m.mean_speed_m_s, kSpeed_m_s, kRoundoff);
  EXPECT_NEAR(m.last_half_speed_m_s, kSpeed_m_s, kRoundoff);
  EXPECT_NEAR(m.rim_travel_m, kRimSpeed_m_s * run_time_s, kRoundoff);
  EXPECT_NEAR(m.last_half_nominal_speed_m_s, kRimSpeed_m_s, kRoundoff);
  // Slip 1 - v / (omega r) = 0.5, by the wheels and by the body.
  EXPECT_NEAR(m.mean_slip, 0.5, kRoundoff);
  EXPECT_NEAR(m.travel_slip, 0.5, kRoundoff);
  // Sinkage: the last half's mean, the whole run's largest.
  EXPECT_NEAR(m.mean_sinkage_m, 0.02, kRoundoff);
  EXPECT_NEAR(m.max_sinkage_m, 0.02, kRoundoff);
  // The soil absorbs 4 wheels x 2 W over the run.
  EXPECT_NEAR(m.soil_dissipation_J, -4.0 * kSoilPower_W * run_time_s, kRoundoff);
  EXPECT_NEAR(monitor.soil_work_J(), 4.0 * kSoilPower_W * run_time_s, kRoundoff);
  EXPECT_NEAR(m.slip_limited_fraction, 0.25, kRoundoff);
  EXPECT_NEAR(m.yaw_change_rad, 0.0, kRoundoff);
  EXPECT_NEAR(m.max_roll_rad, 0.0, kRoundoff);
  EXPECT_NEAR(m.max_pitch_rad, 0.0, kRoundoff);
  EXPECT_NEAR(m.max_com_rise_m, 0.0, kRoundoff);
  // The narrower side decides: atan(0.4 / 0.3).
  EXPECT_NEAR(m.min_tipover_margin_rad, std::atan(kHalfWidth_m / kComHeight_m), kRoundoff);
}

TEST(RunMonitor, YawTurnRiseAndTippingAreSeen) {
  const terrain::Terrain ground;
  RunMonitor monitor(level_setup(), ground, Vector3d(0.0, 0.0, kComHeight_m), Matrix3d::Identity());
  constexpr double kYawRate_rad_per_step = 0.05;  // beyond pi over the run: must unwrap
  constexpr double kRise_m = 0.01;
  constexpr long kRiseStep = 35;  // not an attitude step: the margin keeps its height
  constexpr long kLiftStep = 60;  // two wheels up on an attitude step
  for (long k = 0; k < kSteps; ++k) {
    Synthetic s = state_after(k);
    if (k == kRiseStep) s.com.z() += kRise_m;
    if (k == kLiftStep) s.wheels[0].in_contact = s.wheels[1].in_contact = false;
    const Matrix3d axes = yawed(kYawRate_rad_per_step * static_cast<double>(k));
    if (k == kSteps - 1) {
      // Between attitude samples the yaw is the last sample's plus the turn since.
      EXPECT_NEAR(monitor.yaw_since_start_rad(axes), kYawRate_rad_per_step * (kSteps - 1),
                  kRoundoff);
    }
    feed(monitor, k, s, axes);
  }
  const RunMetrics m = monitor.finish(state_after(kSteps - 1).com);
  EXPECT_NEAR(m.yaw_change_rad, kYawRate_rad_per_step * (kSteps - 1), 1e-9);
  EXPECT_GT(m.yaw_change_rad, std::numbers::pi);  // unwrapped
  EXPECT_NEAR(m.max_com_rise_m, kRise_m, kRoundoff);
  EXPECT_EQ(m.min_tipover_margin_rad, 0.0);  // stood on four, then on two: tipping
}

TEST(RunMonitor, GaitNominalTravelIsItsPlannedAdvanceAndPointTurnHasNoSlip) {
  const terrain::Terrain ground;
  constexpr double kPlannedPerStep_m = 0.0008;  // a planned body speed of 0.08 m/s
  RunMonitorSetup walking = level_setup();
  walking.driving = false;
  walking.walking = true;
  RunMonitor gait(walking, ground, Vector3d(0.0, 0.0, kComHeight_m), Matrix3d::Identity());
  RunMonitorSetup turning = level_setup();
  turning.driving = false;
  turning.point_turn = true;
  RunMonitor turn(turning, ground, Vector3d(0.0, 0.0, kComHeight_m), Matrix3d::Identity());
  for (long k = 0; k < kSteps; ++k) {
    feed(gait, k, state_after(k), Matrix3d::Identity(), kPlannedPerStep_m);
    feed(turn, k, state_after(k), Matrix3d::Identity());
  }
  const Vector3d end = state_after(kSteps - 1).com;
  const RunMetrics g = gait.finish(end);
  EXPECT_NEAR(g.rim_travel_m, kPlannedPerStep_m * kSteps, kRoundoff);
  EXPECT_NEAR(g.last_half_nominal_speed_m_s, kPlannedPerStep_m / kTimeStep_s, kRoundoff);
  // A gait's slip is the body slip: 1 - 0.05 / 0.08.
  EXPECT_NEAR(g.travel_slip, 1.0 - kSpeed_m_s / (kPlannedPerStep_m / kTimeStep_s), kRoundoff);
  EXPECT_EQ(g.mean_slip, g.travel_slip);
  const RunMetrics t = turn.finish(end);
  EXPECT_TRUE(std::isnan(t.mean_slip));
  EXPECT_TRUE(std::isnan(t.travel_slip));
  EXPECT_EQ(t.rim_travel_m, 0.0);
}

}  // namespace
}  // namespace roverlab::studies
