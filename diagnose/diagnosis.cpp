// Sim-to-real gap diagnosis (see diagnosis.hpp for the method).
#include "diagnose/diagnosis.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <tuple>

#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "engine/terramechanics/constants.hpp"

namespace roverlab::diagnose {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Regime bins of the locate step. Slip: skid, small skid, free rolling, low/medium/high drive.
const std::vector<double> kSlipEdges = {-1.0, -0.6, -0.3, -0.05, 0.05, 0.3, 0.6, 1.0};
// Slip angle [deg]: straight, small, medium, large.
const std::vector<double> kSlipAngleEdges_deg = {0.0, 0.5, 22.5, 47.5, 90.0};
// Loads are binned in terciles only when they vary by more than this ratio (max/min).
constexpr double kLoadSpreadForBins = 1.3;
// Fewest points of a region before its mean residual is tested.
constexpr int kMinRegionPoints = 2;

int bin_of(double value, const std::vector<double>& edges) {
  for (std::size_t i = 1; i < edges.size(); ++i) {
    if (value <= edges[i] || i + 1 == edges.size()) return static_cast<int>(i - 1);
  }
  return 0;
}

std::vector<std::pair<std::string, double>> named_values(const std::vector<FreeParameter>& params,
                                                         const SingleWheelModel& model) {
  std::vector<std::pair<std::string, double>> out;
  for (const auto& p : params) out.emplace_back(p.key, get_model_parameter(model, p.key));
  return out;
}

// Sum of squared normalized residuals and count over the used channels.
struct Chi2 {
  double sum = 0.0;
  int count = 0;
  [[nodiscard]] double gap() const { return count ? std::sqrt(sum / count) : kNaN; }
};

Chi2 chi2_of(const std::vector<MeasuredPoint>& points, const std::vector<Prediction>& predictions,
             const ChannelUncertainty& u, const std::array<bool, 4>& use,
             const std::vector<std::size_t>* subset = nullptr, int only_channel = -1) {
  Chi2 c;
  auto add = [&](std::size_t i) {
    if (!predictions[i].ok) return;
    for (std::size_t k = 0; k < 4; ++k) {
      if (!use[k] || !std::isfinite(points[i].values[k])) continue;
      if (only_channel >= 0 && static_cast<int>(k) != only_channel) continue;
      const double z = (predictions[i].values[k] - points[i].values[k]) / u.sigma[k];
      c.sum += z * z;
      ++c.count;
    }
  };
  if (subset) {
    for (const std::size_t i : *subset) add(i);
  } else {
    for (std::size_t i = 0; i < points.size(); ++i) add(i);
  }
  return c;
}

std::vector<Prediction> predict_all(const SingleWheelModel& model,
                                    const std::vector<MeasuredPoint>& points,
                                    const tm::GaussLegendreRule& rule) {
  std::vector<Prediction> out;
  out.reserve(points.size());
  for (const auto& p : points) out.push_back(predict_point(model, p, rule));
  return out;
}

// One model family to evaluate: effects on top of the baseline and its free parameters.
struct Family {
  SingleWheelModel start;
  std::vector<FreeParameter> parameters;
};

struct FamilyResult {
  CalibrationResult full;                 // fitted on all points
  std::vector<Prediction> in_sample;
  std::vector<Prediction> heldout;        // each point predicted by the fold that left it out
  Chi2 heldout_chi2;
};

}  // namespace

Diagnosis run_diagnosis(const MeasuredData& data, const DiagnosisSetup& setup,
                        const DiagnosisOptions& options) {
  const auto started = std::chrono::steady_clock::now();
  Diagnosis d;
  const tm::GaussLegendreRule rule(tm::kDefaultNodesPerRegion);

  // Points in the model's domain (|slip angle| < 90 deg) and in the setup's selection.
  int outside_domain = 0, deselected = 0;
  for (const auto& p : data.points) {
    if (std::abs(p.slip_angle_deg) >= 90.0) {
      ++outside_domain;
      continue;
    }
    if (!uses_point(setup, p)) {
      ++deselected;
      continue;
    }
    d.points.push_back(p);
  }
  if (outside_domain > 0) {
    d.notes.push_back(std::to_string(outside_domain) +
                      " points at |slip angle| = 90 deg are outside the model's domain and "
                      "were not used");
  }
  if (deselected > 0) {
    d.notes.push_back(std::to_string(deselected) +
                      " points outside the setup's \"use\" ranges were not used");
  }
  if (d.points.empty()) {  // read_setup rejects such a setup and data already
    input::ErrorSink sink(data.file);
    sink.add("", "at least one row with |slip angle| < 90 deg kept by the setup's \"use\" filter",
             std::to_string(outside_domain) + " rows outside the domain, " +
                 std::to_string(deselected) + " excluded by the \"use\" filter");
    sink.throw_if_any();
  }
  for (const auto& note : setup.excluded_candidates) d.notes.push_back("candidate left out: " + note);

  // Uncertainty: stated values win; else pooled repeats with floors.
  d.uncertainty = estimate_uncertainty(data);
  for (const Channel c : kAllChannels) {
    const std::size_t k = channel_index(c);
    if (setup.stated_uncertainty[k]) {
      d.uncertainty.sigma[k] = *setup.stated_uncertainty[k];
      d.uncertainty.origin[k] = "stated in the setup";
    }
    d.channels[k] = data.has_channel[k];
  }

  // Held-out groups: whole conditions (slip, slip angle, pass), round-robin in sorted order.
  std::set<Condition> conditions;
  for (const auto& p : d.points) conditions.insert(condition_of(p));
  d.folds = std::min<int>(setup.folds, static_cast<int>(conditions.size()));
  std::map<Condition, int> fold_of_condition;
  {
    int j = 0;
    for (const auto& c : conditions) fold_of_condition[c] = (j++) % std::max(d.folds, 1);
  }
  std::vector<int> fold(d.points.size());
  for (std::size_t i = 0; i < d.points.size(); ++i) fold[i] = fold_of_condition[condition_of(d.points[i])];

  const int threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
  tbb::task_arena arena(threads);

  // Fits a family on all points and on each training fold (in parallel), predicting held out.
  auto evaluate_family = [&](const Family& family, const SingleWheelModel* warm) {
    FamilyResult result;
    SingleWheelModel start = warm ? *warm : family.start;
    result.full = calibrate(start, family.parameters, d.points, d.uncertainty, d.channels, rule,
                            Solver::levenberg_marquardt);
    result.in_sample = predict_all(result.full.model, d.points, rule);
    result.heldout.assign(d.points.size(), Prediction{});
    std::vector<std::vector<Prediction>> per_fold(static_cast<std::size_t>(d.folds));
    arena.execute([&] {
      tbb::parallel_for(0, d.folds, [&](int f) {
        std::vector<MeasuredPoint> train, test;
        for (std::size_t i = 0; i < d.points.size(); ++i) {
          (fold[i] == f ? test : train).push_back(d.points[i]);
        }
        // Warm start from the full fit: the fold fits then differ by the held-out data only.
        const CalibrationResult fit = calibrate(result.full.model, family.parameters, train,
                                                d.uncertainty, d.channels, rule,
                                                Solver::levenberg_marquardt);
        per_fold[static_cast<std::size_t>(f)] = predict_all(fit.model, test, rule);
      });
    });
    std::vector<std::size_t> cursor(static_cast<std::size_t>(d.folds), 0);
    for (std::size_t i = 0; i < d.points.size(); ++i) {
      const auto f = static_cast<std::size_t>(fold[i]);
      result.heldout[i] = per_fold[f][cursor[f]++];
    }
    result.heldout_chi2 = chi2_of(d.points, result.heldout, d.uncertainty, d.channels);
    return result;
  };

  // 1. Baseline.
  const Family baseline_family{setup.model, setup.calibrate};
  const FamilyResult baseline = evaluate_family(baseline_family, nullptr);
  d.baseline_model = baseline.full.model;
  d.calibrated = named_values(setup.calibrate, d.baseline_model);
  d.baseline_quality = baseline.full.quality;
  d.baseline_predictions = baseline.in_sample;
  d.baseline_heldout = baseline.heldout;
  d.baseline_heldout_gap = baseline.heldout_chi2.gap();
  if (!baseline.full.converged) d.notes.push_back("baseline calibration: " + baseline.full.message);

  // 2. Locate: mean normalized residual per channel and regime cell; merge adjacent slip bins.
  std::vector<double> loads;
  for (const auto& p : d.points) loads.push_back(p.vertical_load_N);
  std::sort(loads.begin(), loads.end());
  const bool load_bins = loads.front() > 0 && loads.back() / loads.front() > kLoadSpreadForBins;
  const std::vector<double> load_edges =
      load_bins ? std::vector<double>{loads.front(), loads[loads.size() / 3],
                                      loads[2 * loads.size() / 3], loads.back()}
                : std::vector<double>{loads.front(), loads.back()};
  for (const Channel c : kAllChannels) {
    const std::size_t k = channel_index(c);
    if (!d.channels[k]) continue;
    // cell key: (slip angle bin, pass, load bin) -> slip bin -> members
    std::map<std::tuple<int, int, int>, std::map<int, std::vector<std::size_t>>> cells;
    for (std::size_t i = 0; i < d.points.size(); ++i) {
      const auto& p = d.points[i];
      if (!std::isfinite(p.values[k]) || !d.baseline_predictions[i].ok) continue;
      cells[{bin_of(std::abs(p.slip_angle_deg), kSlipAngleEdges_deg), p.pass,
             bin_of(p.vertical_load_N, load_edges)}][bin_of(p.slip, kSlipEdges)]
          .push_back(i);
    }
    for (const auto& [group, by_slip] : cells) {
      // Test each slip bin, then merge runs of adjacent significant bins of one direction.
      struct Tested { int bin; std::vector<std::size_t> members; double mean_z; int sign; };
      std::vector<Tested> tested;
      for (const auto& [bin, members] : by_slip) {
        if (static_cast<int>(members.size()) < kMinRegionPoints) continue;
        double sum_z = 0.0;
        for (const std::size_t i : members) {
          sum_z += (d.baseline_predictions[i].values[k] - d.points[i].values[k]) / d.uncertainty.sigma[k];
        }
        const double mean_z = sum_z / static_cast<double>(members.size());
        const bool significant =
            std::abs(mean_z) * std::sqrt(static_cast<double>(members.size())) > options.location_threshold;
        tested.push_back({bin, members, mean_z, significant ? (mean_z > 0 ? 1 : -1) : 0});
      }
      for (std::size_t a = 0; a < tested.size();) {
        if (tested[a].sign == 0) { ++a; continue; }
        std::size_t b = a;
        while (b + 1 < tested.size() && tested[b + 1].sign == tested[a].sign &&
               tested[b + 1].bin == tested[b].bin + 1) {
          ++b;
        }
        Location loc;
        loc.channel = c;
        loc.model_high = tested[a].sign > 0;
        double sum_r = 0.0, sum_abs = 0.0, sum_z = 0.0, sum_measured = 0.0;
        loc.slip_min = 1e9; loc.slip_max = -1e9;
        loc.slip_angle_min_deg = 1e9; loc.slip_angle_max_deg = -1e9;
        loc.load_min_N = 1e18; loc.load_max_N = -1e18;
        loc.pass_min = 1 << 30; loc.pass_max = 0;
        for (std::size_t t = a; t <= b; ++t) {
          for (const std::size_t i : tested[t].members) {
            const auto& p = d.points[i];
            const double r = d.baseline_predictions[i].values[k] - p.values[k];
            sum_r += r;
            sum_abs += std::abs(p.values[k]);
            sum_measured += p.values[k];
            sum_z += r / d.uncertainty.sigma[k];
            loc.slip_min = std::min(loc.slip_min, p.slip);
            loc.slip_max = std::max(loc.slip_max, p.slip);
            loc.slip_angle_min_deg = std::min(loc.slip_angle_min_deg, std::abs(p.slip_angle_deg));
            loc.slip_angle_max_deg = std::max(loc.slip_angle_max_deg, std::abs(p.slip_angle_deg));
            loc.load_min_N = std::min(loc.load_min_N, p.vertical_load_N);
            loc.load_max_N = std::max(loc.load_max_N, p.vertical_load_N);
            loc.pass_min = std::min(loc.pass_min, p.pass);
            loc.pass_max = std::max(loc.pass_max, p.pass);
            loc.members.push_back(i);
          }
        }
        loc.points = static_cast<int>(loc.members.size());
        loc.normalized_residual = sum_z / loc.points;
        loc.relative_error = sum_abs > 0 ? sum_r / sum_abs : kNaN;
        loc.mean_measured = sum_measured / loc.points;
        d.locations.push_back(std::move(loc));
        a = b + 1;
      }
    }
  }
  // Most significant first.
  std::sort(d.locations.begin(), d.locations.end(), [](const Location& x, const Location& y) {
    return std::abs(x.normalized_residual) * std::sqrt(x.points) >
           std::abs(y.normalized_residual) * std::sqrt(y.points);
  });

  // 3. Attribute: greedy forward selection.
  SingleWheelModel current_model = d.baseline_model;
  std::vector<FreeParameter> current_params = setup.calibrate;
  FamilyResult current = baseline;
  double current_score = baseline.heldout_chi2.sum;
  std::vector<tm::EffectId> remaining = setup.candidate_effects;
  for (int round = 1; round <= options.max_effects && !remaining.empty(); ++round) {
    std::vector<FamilyResult> results(remaining.size());
    std::vector<Family> families(remaining.size());
    for (std::size_t c = 0; c < remaining.size(); ++c) {
      families[c].start = current_model;
      enable_effect(families[c].start, remaining[c]);
      families[c].parameters = current_params;
      for (const auto& p : effect_free_parameters(remaining[c])) families[c].parameters.push_back(p);
    }
    // Candidates in parallel (each one's folds in parallel inside): every fit is independent.
    arena.execute([&] {
      tbb::parallel_for(std::size_t{0}, remaining.size(), [&](std::size_t c) {
        results[c] = evaluate_family(families[c], nullptr);
      });
    });
    std::vector<std::size_t> order(remaining.size());
    std::iota(order.begin(), order.end(), 0);
    std::vector<CandidateScore> scores(remaining.size());
    for (std::size_t c = 0; c < remaining.size(); ++c) {
      CandidateScore& s = scores[c];
      s.effects = d.chosen;
      s.effects.push_back(remaining[c]);
      s.added = remaining[c];
      s.round = round;
      s.extra_parameters = static_cast<int>(families[c].parameters.size() - current_params.size());
      s.parameters = named_values(families[c].parameters, results[c].full.model);
      s.gap_before = current.full.quality.gap;
      s.gap_after = results[c].full.quality.gap;
      s.heldout_gap_before = current.heldout_chi2.gap();
      s.heldout_gap_after = results[c].heldout_chi2.gap();
      // AIC-style: held-out chi-square + 2 per parameter beyond the baseline's.
      s.score = results[c].heldout_chi2.sum +
                2.0 * static_cast<double>(families[c].parameters.size() - setup.calibrate.size());
    }
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return scores[a].score < scores[b].score;
    });
    for (const std::size_t c : order) d.candidates.push_back(scores[c]);
    const std::size_t best = order.front();
    const bool beyond_noise =
        scores[best].heldout_gap_after <
            scores[best].heldout_gap_before * (1.0 - options.min_relative_improvement) &&
        scores[best].score < current_score;
    if (!beyond_noise) break;
    d.chosen.push_back(remaining[best]);
    current_model = results[best].full.model;
    current_params = families[best].parameters;
    current_score = scores[best].score;
    current = std::move(results[best]);
    remaining.erase(remaining.begin() + static_cast<std::ptrdiff_t>(best));
  }

  // 4. Shrink.
  d.chosen_model = current.full.model;
  d.chosen_parameters = named_values(current_params, d.chosen_model);
  d.chosen_quality = current.full.quality;
  d.chosen_predictions = current.in_sample;
  d.chosen_heldout = current.heldout;
  d.heldout_gap_before = baseline.heldout_chi2.gap();
  d.heldout_gap_after = current.heldout_chi2.gap();
  d.shrink = 1.0 - d.heldout_gap_after / d.heldout_gap_before;
  for (Location& loc : d.locations) {
    const int k = static_cast<int>(channel_index(loc.channel));
    loc.heldout_gap_before =
        chi2_of(d.points, d.baseline_heldout, d.uncertainty, d.channels, &loc.members, k).gap();
    loc.heldout_gap_after =
        chi2_of(d.points, d.chosen_heldout, d.uncertainty, d.channels, &loc.members, k).gap();
  }
  d.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return d;
}

}  // namespace roverlab::diagnose
