// Diagnosis setups: what `roverlab diagnose` would fail on is rejected up front with exit 2 and
// a pointer (setup JSON Pointer, or measured file and line); calibrated keys need no start value
// in the soil; a setup without "calibrate" diagnoses a fixed model. Small synthetic data from
// the model itself (quasi-static, no noise), so every test runs in seconds.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "app/diagnose_command.hpp"
#include "app/run_command.hpp"
#include "diagnose/diagnosis.hpp"
#include "diagnose/setup.hpp"
#include "engine/terramechanics/constants.hpp"
#include "tests/support/scratch_dir.hpp"

namespace roverlab::diagnose {
namespace {

namespace fs = std::filesystem;

// The truth of the synthetic data: a complete custom soil (no base), the RCAST-like wheel.
constexpr const char* kWheel = R"({"radius_m": 0.1, "width_m": 0.06})";
constexpr const char* kSoilWithoutFriction =
    R"({"n": 1.1, "k_c": 10302.0, "k_phi": 2886000.0, "shear_modulus_m": 0.015})";
constexpr double kTrueFrictionAngle_deg = 33.0;
constexpr double kTrueRollingResistance = 0.12;
constexpr double kLoad_N = 60.0;
// Stated noise of the synthetic data [N], [m]: the floors of a CMU-like testbed.
constexpr const char* kUncertainty = R"({"drawbar_pull_N": 0.6, "sinkage_m": 0.0005})";

SingleWheelModel truth_model(bool rolling_resistance) {
  SingleWheelModel m;
  m.wheel.radius_m = 0.1;
  m.wheel.width_m = 0.06;
  m.soil.n = 1.1;
  m.soil.k_c = 10302.0;
  m.soil.k_phi = 2886000.0;
  m.soil.shear_modulus_m = 0.015;
  m.soil.lateral_shear_modulus_m = 0.015;
  set_model_parameter(m, "friction_angle_deg", kTrueFrictionAngle_deg);
  if (rolling_resistance) {
    m.effects.rolling_resistance.enabled = true;
    m.effects.rolling_resistance.coefficient = kTrueRollingResistance;
  }
  return m;
}

// Drawbar pull and sinkage of the model at 8 slips from -0.3 to 0.75 (one row each).
MeasuredData synthetic_data(const SingleWheelModel& model, std::vector<double> slips = {
                                -0.3, -0.1, 0.05, 0.15, 0.3, 0.45, 0.6, 0.75}) {
  MeasuredData data;
  data.file = "synthetic.csv";
  data.has_channel[channel_index(Channel::drawbar_pull_N)] = true;
  data.has_channel[channel_index(Channel::sinkage_m)] = true;
  const tm::GaussLegendreRule rule(tm::kDefaultNodesPerRegion);
  int line = 2;
  for (const double slip : slips) {
    MeasuredPoint p;
    p.slip = slip;
    p.vertical_load_N = kLoad_N;
    p.line = line++;
    const Prediction truth = predict_point(model, p, rule);
    EXPECT_TRUE(truth.ok) << "slip " << slip;
    p.values[channel_index(Channel::drawbar_pull_N)] =
        truth.values[channel_index(Channel::drawbar_pull_N)];
    p.values[channel_index(Channel::sinkage_m)] = truth.values[channel_index(Channel::sinkage_m)];
    data.points.push_back(p);
  }
  return data;
}

std::string setup_text(const std::string& soil, const std::string& extra) {
  return std::string(R"({"wheel": )") + kWheel + R"(, "soil": )" + soil +
         R"(, "uncertainty": )" + kUncertainty + R"(, "folds": 2)" + extra + "}";
}

DiagnosisSetup setup_of(const std::string& text, const MeasuredData& data) {
  return read_setup(input::Json::parse(text), "setup.json", data);
}

// Every error of a rejected setup, formatted; "" if it was accepted.
std::string rejection_of(const std::string& text, const MeasuredData& data) {
  try {
    (void)setup_of(text, data);
  } catch (const input::InputErrors& errors) {
    return errors.what();
  }
  return "";
}

const std::string kFullSoil =
    R"({"n": 1.1, "k_c": 10302.0, "k_phi": 2886000.0, "shear_modulus_m": 0.015, "friction_angle_deg": 33})";

// --- calibrated keys need no start value --------------------------------------------------------

TEST(DiagnosisSetupRules, CalibratedKeyWithoutSoilValueStartsAtTheBoundsMidpoint) {
  const MeasuredData data = synthetic_data(truth_model(false));
  const DiagnosisSetup setup =
      setup_of(setup_text(kSoilWithoutFriction,
                          R"(, "calibrate": {"friction_angle_deg": [20, 44]}, "candidate_effects": [])"),
               data);
  ASSERT_EQ(setup.calibrate.size(), 1u);
  EXPECT_EQ(setup.calibrate[0].initial, 32.0);  // (20 + 44) / 2, the documented rule
  EXPECT_EQ(get_model_parameter(setup.model, "friction_angle_deg"), 32.0);
  const Diagnosis d = run_diagnosis(data, setup);
  ASSERT_EQ(d.calibrated.size(), 1u);
  // Noise-free data of the model itself: the fit returns the truth.
  constexpr double kFitTolerance_deg = 0.05;
  EXPECT_NEAR(d.calibrated[0].second, kTrueFrictionAngle_deg, kFitTolerance_deg);
  EXPECT_LT(d.baseline_quality.gap, 0.1);
}

TEST(DiagnosisSetupRules, MissingSoilValueIsStillRequiredWhenNotCalibrated) {
  const MeasuredData data = synthetic_data(truth_model(false));
  const std::string e = rejection_of(setup_text(kSoilWithoutFriction, ""), data);
  EXPECT_NE(e.find("setup.json: /soil/friction_angle_deg: expected a value (required unless"),
            std::string::npos)
      << e;
}

// --- a fixed model ----------------------------------------------------------------------------

TEST(DiagnosisSetupRules, WithoutCalibrateTheCandidatesFitOnlyTheirOwnParameters) {
  const MeasuredData data = synthetic_data(truth_model(true));
  for (const char* calibrate : {"", R"(, "calibrate": {})"}) {
    const DiagnosisSetup setup = setup_of(
        setup_text(kFullSoil, std::string(calibrate) + R"(, "candidate_effects": ["rolling_resistance"])"),
        data);
    EXPECT_TRUE(setup.calibrate.empty());
    const Diagnosis d = run_diagnosis(data, setup);
    EXPECT_TRUE(d.calibrated.empty());
    // The soil stays as given.
    EXPECT_DOUBLE_EQ(get_model_parameter(d.baseline_model, "friction_angle_deg"),
                     kTrueFrictionAngle_deg);
    ASSERT_EQ(d.chosen.size(), 1u) << "gap " << d.heldout_gap_before << " -> " << d.heldout_gap_after;
    EXPECT_EQ(d.chosen[0], tm::EffectId::rolling_resistance);
    ASSERT_EQ(d.chosen_parameters.size(), 1u);
    EXPECT_EQ(d.chosen_parameters[0].first, "rolling_resistance.coefficient");
    constexpr double kFitTolerance = 1e-3;
    EXPECT_NEAR(d.chosen_parameters[0].second, kTrueRollingResistance, kFitTolerance);
    EXPECT_GT(d.shrink, 0.5);
  }
}

// --- bounds within each parameter's valid range -----------------------------------------------

TEST(DiagnosisSetupRules, CalibrationBoundsMustLieInsideTheParameterRange) {
  const MeasuredData data = synthetic_data(truth_model(false));
  const std::string e = rejection_of(
      setup_text(kFullSoil, R"(, "calibrate": {"cohesion_Pa": [-1e9, 1e9], "k_c": [-1e308, 1e308],
                                               "friction_angle_deg": [0, 45]})"),
      data);
  for (const char* piece :
       {"/calibrate/cohesion_Pa/0: expected a lower bound: a number >= 0 [Pa] (the valid range of "
        "cohesion_Pa), found -1e+09",
        "/calibrate/k_c/0: expected a lower bound: a number in [-1e+10, 1e+10]",
        "/calibrate/k_c/1: expected an upper bound: a number in [-1e+10, 1e+10]",
        "/calibrate/friction_angle_deg/0: expected a lower bound: a number in (0, 90) [deg]"}) {
    EXPECT_NE(e.find(piece), std::string::npos) << piece << "\n" << e;
  }
}

TEST(DiagnosisSetupRules, StatedUncertaintyOutsideItsRangeIsRejected) {
  const MeasuredData data = synthetic_data(truth_model(false));
  std::string text = setup_text(kFullSoil, "");
  text.replace(text.find(R"("drawbar_pull_N": 0.6)"), 21, R"("drawbar_pull_N": 5e-324)");
  const std::string e = rejection_of(text, data);
  EXPECT_NE(e.find("/uncertainty/drawbar_pull_N: expected a number in [1e-09, 1e+09] [N], found 5e-324"),
            std::string::npos)
      << e;
}

TEST(DiagnosisSetupRules, TinyWheelIsRejected) {
  const MeasuredData data = synthetic_data(truth_model(false));
  std::string text = setup_text(kFullSoil, "");
  text.replace(text.find(R"("radius_m": 0.1)"), 15, R"("radius_m": 1e-9)");
  const std::string e = rejection_of(text, data);
  EXPECT_NE(e.find("/wheel/radius_m: expected a number in [0.01, 5] [m], found 1e-09"),
            std::string::npos)
      << e;
}

// --- the point selection -------------------------------------------------------------------------

TEST(DiagnosisSetupRules, UseFilterExcludingEveryRowIsNamed) {
  const MeasuredData data = synthetic_data(truth_model(false));
  const std::string e = rejection_of(setup_text(kFullSoil, R"(, "use": {"slip": [0.9, 1]})"), data);
  EXPECT_NE(e.find("setup.json: /use/slip: expected a \"use\" filter that keeps at least one row of "
                   "synthetic.csv, found a filter that excluded every one of its 8 rows"),
            std::string::npos)
      << e;
}

TEST(DiagnosisSetupRules, RowsAtOneConditionAreRejectedNamingTheMeasuredFile) {
  for (const std::vector<double>& slips : {std::vector<double>{0.3}, std::vector<double>{0.3, 0.3, 0.301}}) {
    const MeasuredData data = synthetic_data(truth_model(false), slips);
    const std::string e = rejection_of(setup_text(kFullSoil, ""), data);
    EXPECT_NE(e.find("synthetic.csv: line "), std::string::npos) << e;
    EXPECT_NE(e.find("expected rows at two or more test conditions"), std::string::npos) << e;
  }
}

// --- at the command line: exit 2, never 3 -----------------------------------------------------

TEST(DiagnosisSetupRules, CommandExitsTwoOnAOneRowFile) {
  const test::ScratchDir dir;
  {
    std::ofstream csv(dir.path() / "one_row.csv");
    csv << "slip,vertical_load_N,drawbar_pull_N\n0.2,60,10\n";
    std::ofstream setup(dir.path() / "setup.json");
    setup << setup_text(kFullSoil, "");
  }
  app::DiagnoseArguments args;
  args.measured = (dir.path() / "one_row.csv").string();
  args.setup = (dir.path() / "setup.json").string();
  args.out_dir = (dir.path() / "out").string();
  std::ostringstream out, err;
  EXPECT_EQ(app::diagnose_command(args, out, err), app::kExitBadInput) << err.str();
  EXPECT_NE(err.str().find("one_row.csv: line 2: expected rows at two or more test conditions"),
            std::string::npos)
      << err.str();
}

}  // namespace
}  // namespace roverlab::diagnose
