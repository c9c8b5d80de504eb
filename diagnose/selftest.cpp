// Diagnosis self-test (see selftest.hpp).
#include "diagnose/selftest.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <random>
#include <sstream>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <tbb/info.h>

#include "engine/terramechanics/builtin_soils.hpp"
#include "engine/terramechanics/constants.hpp"

namespace roverlab::diagnose {
namespace {

// Noise like the CMU testbed's: forces 1 % of the load, sinkage 0.5 mm; torque as a
// force at a 5 cm lever.
constexpr double kForceNoiseFractionOfLoad = 0.01;
constexpr double kSinkageNoise_m = 0.0005;
constexpr double kTorqueLever_m = 0.05;
// Held-out groups and greedy rounds of the self-test (one effect is withheld, so two rounds
// show whether a second one would be added; four groups keep the matrix within minutes).
constexpr int kSelftestFolds = 4;
constexpr int kSelftestMaxEffects = 2;
// Targets of the issue.
constexpr double kTargetRight = 0.9;
constexpr double kTargetShrink = 0.5;
constexpr double kTargetControlNone = 0.9;

// The synthetic test rig: the RCAST single-wheel testbed of the Table 4 study (r 0.10 m,
// b 0.06 m, 18 grousers of 10 mm) on the tuned MIT sand of Table 4, whose rim adhesion limit
// (mu = 0.35 < tan phi) keeps the grouser effect distinguishable from a stronger soil.
SingleWheelModel truth_base() {
  SingleWheelModel m;
  m.wheel = {0.10, 0.06, {18, 0.01, 0.1}};
  m.soil = terramechanics::find_builtin_soil("mit_dry_sand_tuned")->parameters;
  return m;
}

// Conditions: slips in skid and drive, straight and at 20 deg, passes 1-2, two loads (60 and
// 100 N: sinkage 18-30 mm, deep enough for the bulldozing term to stand above the noise).
std::vector<MeasuredPoint> conditions() {
  std::vector<MeasuredPoint> points;
  int line = 2;
  for (const double load : {60.0, 100.0}) {
    for (const int pass : {1, 2}) {
      for (const double angle : {0.0, 20.0}) {
        for (const double slip : {-0.5, -0.2, 0.0, 0.1, 0.2, 0.3, 0.45, 0.6, 0.8}) {
          MeasuredPoint p;
          p.slip = slip;
          p.slip_angle_deg = angle;
          p.pass = pass;
          p.vertical_load_N = load;
          p.line = line++;
          points.push_back(p);
        }
      }
    }
  }
  return points;
}

struct Truth {
  std::string effect;  // "none" or id
  std::vector<std::pair<std::string, double>> settings;
};

std::vector<std::vector<Truth>> truths() {
  // Per effect, two strengths in increasing order: the published or default value of the
  // effect's parameter and a second level (rolling resistance: the paper's Table 4 value 0.05
  // and twice it; bulldozing: the cited form and twice it; lateral: K_y = 2 K_x and K_y = K_x;
  // slip sinkage: half and about the CMU calibration; multipass: reload ratio 30 and 10).
  return {
      {{"grousers", {{"grousers.passive_thrust_factor", 0.5}}}, {"grousers", {{"grousers.passive_thrust_factor", 1.0}}}},
      {{"slip_sinkage", {{"slip_sinkage.n1_drive", 0.15}, {"slip_sinkage.n1_skid", 0.15}}},
       {"slip_sinkage", {{"slip_sinkage.n1_drive", 0.3}, {"slip_sinkage.n1_skid", 0.3}}}},
      {{"bulldozing", {{"bulldozing.coefficient", 1.0}}}, {"bulldozing", {{"bulldozing.coefficient", 2.0}}}},
      {{"lateral", {{"lateral_shear_modulus_m", 0.03}}}, {"lateral", {{"lateral_shear_modulus_m", 0.015}}}},
      {{"multipass", {{"multipass.reload_stiffness_ratio", 30.0}}}, {"multipass", {{"multipass.reload_stiffness_ratio", 10.0}}}},
      {{"rolling_resistance", {{"rolling_resistance.coefficient", 0.05}}},
       {"rolling_resistance", {{"rolling_resistance.coefficient", 0.10}}}},
  };
}

// Box–Muller from a 64-bit Mersenne twister: the same numbers on every platform.
double gaussian(std::mt19937_64& rng) {
  const double u1 = (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53;
  const double u2 = (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.141592653589793 * u2);
}

SelftestRun run_one(const Truth& truth, unsigned seed) {
  const auto started = std::chrono::steady_clock::now();
  SelftestRun run;
  run.truth = truth.effect;
  run.seed = seed;
  for (const auto& [k, v] : truth.settings) {
    std::ostringstream s;
    s << k << " = " << v;
    run.strength += (run.strength.empty() ? "" : ", ") + s.str();
  }
  if (run.strength.empty()) run.strength = "noise only";

  // Synthesise.
  SingleWheelModel model = truth_base();
  if (truth.effect != "none") enable_effect(model, *effect_from_name(truth.effect));
  for (const auto& [k, v] : truth.settings) set_model_parameter(model, k, v);
  if (truth.effect == "lateral") {
    // The lateral strength is K_y; K_x stays that of the soil.
  }
  const terramechanics::GaussLegendreRule rule(terramechanics::kDefaultNodesPerRegion);
  MeasuredData data;
  data.file = "<selftest " + truth.effect + " seed " + std::to_string(seed) + ">";
  data.has_channel = {true, true, true, true};
  std::mt19937_64 rng(seed);
  for (MeasuredPoint p : conditions()) {
    const Prediction exact = predict_point(model, p, rule);
    if (!exact.ok) continue;
    const double force_sigma = kForceNoiseFractionOfLoad * p.vertical_load_N;
    p.values[channel_index(Channel::drawbar_pull_N)] = exact.values[channel_index(Channel::drawbar_pull_N)] + force_sigma * gaussian(rng);
    p.values[channel_index(Channel::lateral_force_N)] = exact.values[channel_index(Channel::lateral_force_N)] + force_sigma * gaussian(rng);
    p.values[channel_index(Channel::torque_Nm)] = exact.values[channel_index(Channel::torque_Nm)] + force_sigma * kTorqueLever_m * gaussian(rng);
    p.values[channel_index(Channel::sinkage_m)] = exact.values[channel_index(Channel::sinkage_m)] + kSinkageNoise_m * gaussian(rng);
    data.points.push_back(p);
  }

  // Diagnose with the effect withheld: baseline = no effect, shear parameters calibrated from
  // perturbed start values, stated noise (the median load's 1 %).
  DiagnosisSetup setup;
  setup.file = "<selftest>";
  setup.model = truth_base();
  setup.model.soil.friction_angle_rad = 29.0 * 3.141592653589793 / 180.0;
  setup.model.soil.shear_modulus_m = 0.02;
  setup.model.soil.lateral_shear_modulus_m = 0.02;
  setup.soil_name = "mit_dry_sand_measured (perturbed start)";
  setup.calibrate = {{"friction_angle_deg", 20.0, 45.0}, {"shear_modulus_m", 0.002, 0.05}};
  for (const auto id : terramechanics::kAllEffectIds) {
    if (id != terramechanics::EffectId::dynamic_contact) setup.candidate_effects.push_back(id);
  }
  // Stated noise: 1 % of the mean load.
  const double force_sigma = kForceNoiseFractionOfLoad * 80.0;
  setup.stated_uncertainty = {force_sigma, force_sigma * kTorqueLever_m, kSinkageNoise_m, force_sigma};
  setup.folds = kSelftestFolds;
  DiagnosisOptions options;
  options.threads = 1;  // the runs themselves are parallel
  options.max_effects = kSelftestMaxEffects;
  const Diagnosis d = run_diagnosis(data, setup, options);
  run.verdict = d.chosen.empty() ? "none" : std::string(terramechanics::to_string(d.chosen.front()));
  for (const auto id : d.chosen) run.chosen.emplace_back(terramechanics::to_string(id));
  run.heldout_gap_before = d.heldout_gap_before;
  run.heldout_gap_after = d.heldout_gap_after;
  run.shrink = d.shrink;
  run.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return run;
}

}  // namespace

SelftestOptions SelftestOptions::quick(int threads) {
  SelftestOptions o;
  o.seeds = {1};
  o.control_seeds = {11, 12, 13};
  o.strengths = 1;
  o.threads = threads;
  return o;
}

bool SelftestResult::meets_targets() const {
  return right_rate >= kTargetRight && control_none_rate >= kTargetControlNone &&
         min_shrink_when_right >= kTargetShrink;
}

SelftestResult run_selftest(const SelftestOptions& options) {
  const auto started = std::chrono::steady_clock::now();
  std::vector<std::pair<Truth, unsigned>> jobs;
  for (const auto& levels : truths()) {
    for (int s = 0; s < std::min<int>(options.strengths, static_cast<int>(levels.size())); ++s) {
      // The strongest levels first when fewer are asked for.
      const Truth& truth = levels[levels.size() - 1 - static_cast<std::size_t>(s)];
      for (const unsigned seed : options.seeds) jobs.emplace_back(truth, seed);
    }
  }
  for (const unsigned seed : options.control_seeds) jobs.emplace_back(Truth{"none", {}}, seed);

  SelftestResult result;
  result.runs.resize(jobs.size());
  const int threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, jobs.size(), [&](std::size_t j) {
      result.runs[j] = run_one(jobs[j].first, jobs[j].second);
    });
  });

  result.labels = {"grousers", "slip_sinkage", "bulldozing", "lateral", "multipass",
                   "rolling_resistance", "none"};
  int effect_runs = 0, right = 0, controls = 0, control_none = 0;
  std::vector<double> shrinks;
  for (const auto& run : result.runs) {
    ++result.confusion[run.truth][run.verdict];
    if (std::find(result.labels.begin(), result.labels.end(), run.verdict) == result.labels.end()) {
      result.labels.push_back(run.verdict);
    }
    if (run.truth == "none") {
      ++controls;
      control_none += run.verdict == "none";
    } else {
      ++effect_runs;
      if (run.right()) {
        ++right;
        shrinks.push_back(run.shrink);
      }
    }
  }
  result.right_rate = effect_runs ? static_cast<double>(right) / effect_runs : 0.0;
  result.control_none_rate = controls ? static_cast<double>(control_none) / controls : 0.0;
  std::sort(shrinks.begin(), shrinks.end());
  result.min_shrink_when_right = shrinks.empty() ? 0.0 : shrinks.front();
  result.median_shrink_when_right = shrinks.empty() ? 0.0 : shrinks[shrinks.size() / 2];
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return result;
}

std::string selftest_markdown(const SelftestResult& r) {
  std::ostringstream out;
  out << "Diagnosis self-test: " << r.runs.size() << " runs, " << std::fixed << std::setprecision(1)
      << r.wall_time_s << " s.\n\n| true effect \\ verdict |";
  for (const auto& l : r.labels) out << " " << l << " |";
  out << "\n|---|";
  for (std::size_t i = 0; i < r.labels.size(); ++i) out << "---|";
  out << "\n";
  for (const auto& truth : r.labels) {
    const auto row = r.confusion.find(truth);
    if (row == r.confusion.end()) continue;
    out << "| " << truth << " |";
    for (const auto& verdict : r.labels) {
      const auto cell = row->second.find(verdict);
      out << " " << (cell == row->second.end() ? 0 : cell->second) << " |";
    }
    out << "\n";
  }
  out << std::setprecision(0) << "\nRight effect: " << 100.0 * r.right_rate
      << " % of effect runs (target >= 90 %); no-effect control answered none: "
      << 100.0 * r.control_none_rate << " % (target >= 90 %); held-out shrink when right: min "
      << 100.0 * r.min_shrink_when_right << " %, median " << 100.0 * r.median_shrink_when_right
      << " % (target >= 50 %). " << (r.meets_targets() ? "All targets met." : "TARGETS MISSED.")
      << "\n\n| truth | strength | seed | verdict | chosen | held-out gap before | after | shrink |\n|---|---|---|---|---|---|---|---|\n";
  out << std::setprecision(2);
  for (const auto& run : r.runs) {
    std::string chosen;
    for (const auto& c : run.chosen) chosen += (chosen.empty() ? "" : " + ") + c;
    out << "| " << run.truth << " | " << run.strength << " | " << run.seed << " | " << run.verdict
        << " | " << (chosen.empty() ? "-" : chosen) << " | " << run.heldout_gap_before << " | "
        << run.heldout_gap_after << " | " << run.shrink << " |\n";
  }
  return out.str();
}

}  // namespace roverlab::diagnose
