// SweepStudy and parse_study_or_sweep: the example grouser sweep, a zip sweep, wildcards and
// random axes in a real study, point errors, the bad sweep files, the case limit, determinism,
// and the memory of a 100 000-point sweep.
#include "sweep/sweep_study.hpp"

#include <gtest/gtest.h>

#include "tests/support/expected_files.hpp"
#include "tests/support/scratch_dir.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "studies/single_wheel/single_wheel.hpp"
#include "sweep/case_runner.hpp"

namespace roverlab::sweep {
namespace {

namespace fs = std::filesystem;
using input::InputErrors;
using studies::CaseStatus;
using studies::SingleWheelMetric;

// The limit of `roverlab run` without --max-cases (app/run_command.hpp).
constexpr long long kDefaultMaxCases = 100000;

const fs::path kExample =
    fs::path(ROVERLAB_SOURCE_DIR) / "studies/examples/single_wheel_grouser_sweep.json";

Json load(const fs::path& path) {
  const studies::StudySource source = studies::read_study_file(path);
  return input::parse_json_text(source.text, source.path);
}

// The Table 4 study (studies/examples/single_wheel_table4.json) with a "sweep" member.
Json table4_with(const std::string& sweep) {
  Json document = load(fs::path(ROVERLAB_SOURCE_DIR) / "studies/examples/single_wheel_table4.json");
  document["sweep"] = Json::parse(sweep);
  return document;
}

std::string errors_of(const Json& document, long long max_cases = kDefaultMaxCases) {
  try {
    (void)parse_study_or_sweep(document, "sweep.json", max_cases);
  } catch (const InputErrors& errors) {
    std::string all;
    for (const auto& e : errors.errors()) all += e.format() + "\n";
    return all;
  }
  return "";
}

const SweepStudy& as_sweep(const studies::Study& study) {
  const auto* sweep = dynamic_cast<const SweepStudy*>(&study);
  if (sweep == nullptr) throw std::runtime_error("not a sweep");
  return *sweep;
}

// Bitwise equality of two metric vectors (NaN equal to NaN of the same bits).
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

std::size_t metric(SingleWheelMetric id) { return static_cast<std::size_t>(id); }

TEST(SweepStudy, PlainStudyIsParsedAsItself) {
  const auto study = parse_study_or_sweep(
      load(fs::path(ROVERLAB_SOURCE_DIR) / "studies/examples/single_wheel_table4.json"),
      "table4.json", kDefaultMaxCases);
  EXPECT_EQ(study->case_count(), 7u);
  EXPECT_EQ(dynamic_cast<const SweepStudy*>(study.get()), nullptr);
}

TEST(SweepStudy, ExampleIs24PointsOf7Slips) {
  const auto study = parse_study_or_sweep(load(kExample), kExample.string(), kDefaultMaxCases);
  const SweepStudy& sweep = as_sweep(*study);
  EXPECT_EQ(sweep.point_count(), 24u);  // 3 radii x 2 soils x 4 grouser counts
  EXPECT_EQ(sweep.case_count(), 168u);
  EXPECT_EQ(sweep.type(), "single_wheel");

  std::vector<std::string> parameters, labels;
  for (const auto& c : sweep.parameter_columns()) parameters.push_back(c.name);
  for (const auto& c : sweep.label_columns()) labels.push_back(c.name);
  EXPECT_EQ(parameters, (std::vector<std::string>{"sweep.wheel.radius_m",
                                                  "sweep.wheel.grousers.count", "slip",
                                                  "slip_angle_deg", "pass", "vertical_load_N"}));
  EXPECT_EQ(labels, (std::vector<std::string>{"sweep.soil", "soil", "mode"}));
  EXPECT_EQ(sweep.parameter_columns()[0].unit, "m");
  EXPECT_EQ(sweep.metric_columns().size(), metric(SingleWheelMetric::count));

  // CSV: swept columns first, headed by their pointers; inner indexes shifted past them.
  const auto csv = sweep.csv_columns();
  ASSERT_GE(csv.size(), 4u);
  EXPECT_EQ(csv[0].header, "/wheel/radius_m");
  EXPECT_EQ(csv[1].header, "/soil");
  EXPECT_EQ(csv[1].source, studies::CsvColumn::Source::label);
  EXPECT_EQ(csv[1].index, 0u);
  EXPECT_EQ(csv[2].header, "/wheel/grousers/count");
  EXPECT_EQ(csv[2].index, 1u);
  EXPECT_EQ(csv[3].header, "slip");
  EXPECT_EQ(csv[3].index, 2u);
  const std::vector<double> p = sweep.case_parameters(0);
  for (const auto& column : csv) {
    if (column.source == studies::CsvColumn::Source::parameter) {
      EXPECT_LT(column.index, p.size());
    }
  }
}

TEST(SweepStudy, CasesFollowPointsInGridOrderLastAxisFastest) {
  const auto study = parse_study_or_sweep(load(kExample), kExample.string(), kDefaultMaxCases);
  const SweepStudy& sweep = as_sweep(*study);
  // Point j = ((radius * 2) + soil) * 4 + grouser step; 7 slips per point.
  for (std::size_t i = 0; i < sweep.case_count(); ++i) {
    const std::size_t j = i / 7;
    ASSERT_EQ(sweep.point_of_case(i), j);
    const std::vector<double> p = sweep.case_parameters(i);
    const std::vector<std::string> l = sweep.case_labels(i);
    EXPECT_DOUBLE_EQ(p[0], (std::vector<double>{0.08, 0.10, 0.12})[j / 8]);
    EXPECT_EQ(l[0], (j / 4) % 2 == 0 ? "mit_dry_sand_tuned" : "cloddy");
    EXPECT_EQ(p[1], 9.0 * static_cast<double>(j % 4));
    EXPECT_EQ(l[1], l[0]);  // the inner study's soil label agrees
    const double slips[] = {0.04, 0.15, 0.24, 0.35, 0.46, 0.57, 0.66};
    EXPECT_EQ(p[2], slips[i % 7]);
  }
  EXPECT_EQ(sweep.first_case_of_point(3), 21u);
  EXPECT_EQ(sweep.first_case_of_point(24), 168u);
}

TEST(SweepStudy, CaseResolvedCarriesTheSweptValues) {
  const auto study = parse_study_or_sweep(load(kExample), kExample.string(), kDefaultMaxCases);
  const Json c = study->case_resolved(7 * 23 + 6);  // the last case
  EXPECT_EQ(c["sweep_point"]["index"], 23);
  EXPECT_EQ(c["sweep_point"]["values"]["/wheel/radius_m"], 0.12);
  EXPECT_EQ(c["sweep_point"]["values"]["/soil"], "cloddy");
  EXPECT_EQ(c["sweep_point"]["values"]["/wheel/grousers/count"], 27);
  // ... and the inner resolved case is the swept one.
  EXPECT_EQ(c["wheel"]["radius_m"], 0.12);
  EXPECT_EQ(c["wheel"]["grousers"]["count"], 27);
  EXPECT_EQ(c["soil_name"], "cloddy");
  EXPECT_TRUE(c["effects"].contains("grousers"));
  EXPECT_EQ(c["slips"], Json::parse("[0.66]"));
  EXPECT_FALSE(c.contains("notes"));
  // Count 0: the effect stays on and the case notes that it contributes nothing.
  const Json smooth = study->case_resolved(0);
  EXPECT_EQ(smooth["wheel"]["grousers"]["count"], 0);
  EXPECT_TRUE(smooth["effects"].contains("grousers"));
  ASSERT_TRUE(smooth.contains("notes"));
  ASSERT_EQ(smooth["notes"].size(), 1u);
  EXPECT_NE(smooth["notes"][0].get<std::string>().find("no grousers (count 0)"), std::string::npos);

  const Json r = study->resolved();
  EXPECT_EQ(r["sweep_points"], 24);
  EXPECT_EQ(r["cases"], 168);
  EXPECT_FALSE(r["base"].contains("sweep"));
  EXPECT_TRUE(r["sweep"].contains("grid"));
}

TEST(SweepStudy, EveryCaseOfTheExampleRunsWithFiniteMetrics) {
  const auto study = parse_study_or_sweep(load(kExample), kExample.string(), kDefaultMaxCases);
  for (std::size_t i = 0; i < study->case_count(); ++i) {
    const studies::CaseOutcome outcome = study->run_case(i);
    ASSERT_EQ(outcome.status, CaseStatus::ok) << "case " << i << ": " << outcome.message;
    ASSERT_EQ(outcome.metrics.size(), study->metric_columns().size());
    // Every metric but the dynamic-only drawbar_pull_std_N.
    for (std::size_t m = 0; m < metric(SingleWheelMetric::drawbar_pull_std_N); ++m) {
      EXPECT_TRUE(std::isfinite(outcome.metrics[m]))
          << "case " << i << " metric " << study->metric_columns()[m].name;
    }
  }
}

TEST(SweepStudy, GrousersRaiseDrawbarPullInTheSweep) {
  // The swept grouser count reaches the model: at every radius, soil and slip the 18-grouser
  // wheel pulls more than the smooth one (grouser thrust, docs/model.md §4 grousers).
  const auto study = parse_study_or_sweep(load(kExample), kExample.string(), kDefaultMaxCases);
  const std::size_t dp = metric(SingleWheelMetric::drawbar_pull_N);
  for (std::size_t group = 0; group < 6; ++group) {  // (radius, soil)
    for (std::size_t s = 0; s < 7; ++s) {
      const std::size_t smooth = (group * 4 + 0) * 7 + s;
      const std::size_t grousers18 = (group * 4 + 2) * 7 + s;
      EXPECT_GT(study->run_case(grousers18).metrics[dp], study->run_case(smooth).metrics[dp])
          << "group " << group << " slip " << s;
    }
  }
}

TEST(SweepStudy, GrouserCountSweepStartsAtTheSmoothWheel) {
  // The natural design sweep: the grouser count over 0, 9, 18 with the grousers effect on at
  // every point (no zip of effects). Count 0 is the smooth wheel, bit for bit the result
  // without the grousers effect (and without grousers), in both modes; the drawbar pull grows
  // with the count at s = 0.3.
  for (const char* mode : {"quasi_static", "dynamic"}) {
    SCOPED_TRACE(mode);
    Json document =
        table4_with(R"({"grid": [{"pointer": "/wheel/grousers/count", "values": [0, 9, 18]}]})");
    document["slips"] = Json::array({0.3});
    document["mode"] = mode;
    ASSERT_TRUE(document["effects"].contains("grousers"));
    const auto study = parse_study_or_sweep(document, "count.json", kDefaultMaxCases);
    ASSERT_EQ(study->case_count(), 3u);
    std::vector<studies::CaseOutcome> outcomes;
    for (std::size_t i = 0; i < study->case_count(); ++i) {
      outcomes.push_back(study->run_case(i));
      ASSERT_EQ(outcomes.back().status, CaseStatus::ok) << outcomes.back().message;
    }

    Json smooth = document;
    smooth.erase("sweep");
    smooth["wheel"].erase("grousers");
    smooth["effects"].erase("grousers");
    const auto reference = parse_study_or_sweep(smooth, "smooth.json", kDefaultMaxCases);
    ASSERT_EQ(reference->case_count(), 1u);
    const studies::CaseOutcome smooth_outcome = reference->run_case(0);
    ASSERT_EQ(smooth_outcome.status, CaseStatus::ok) << smooth_outcome.message;
    EXPECT_TRUE(same_bits(outcomes[0].metrics, smooth_outcome.metrics));

    const std::size_t dp = metric(SingleWheelMetric::drawbar_pull_N);
    EXPECT_GT(outcomes[1].metrics[dp], outcomes[0].metrics[dp]);
    EXPECT_GT(outcomes[2].metrics[dp], outcomes[1].metrics[dp]);

    // Only the count-0 case carries the note that the effect contributes nothing.
    const Json zero = study->case_resolved(0);
    ASSERT_TRUE(zero.contains("notes"));
    EXPECT_NE(zero["notes"].dump().find("smooth wheel"), std::string::npos);
    EXPECT_FALSE(study->case_resolved(1).contains("notes"));
    EXPECT_FALSE(study->case_resolved(2).contains("notes"));
    EXPECT_FALSE(reference->case_resolved(0).contains("notes"));  // effect off: nothing to say
  }
}

TEST(SweepStudy, TwoStudiesFromTheSameInputAreIdentical) {
  const Json document = load(kExample);
  const auto a = parse_study_or_sweep(document, "x.json", kDefaultMaxCases);
  const auto b = parse_study_or_sweep(document, "x.json", kDefaultMaxCases);
  ASSERT_EQ(a->case_count(), b->case_count());
  EXPECT_EQ(a->resolved(), b->resolved());
  for (std::size_t i = 0; i < a->case_count(); i += 5) {
    EXPECT_EQ(a->case_resolved(i).dump(), b->case_resolved(i).dump());
    const auto ra = a->run_case(i);
    const auto rb = b->run_case(i);
    EXPECT_EQ(ra.status, rb.status);
    EXPECT_EQ(ra.message, rb.message);
    EXPECT_TRUE(same_bits(ra.metrics, rb.metrics)) << "case " << i;
    // Running again (another order) changes nothing.
    EXPECT_TRUE(same_bits(a->run_case(i).metrics, ra.metrics));
  }
}

TEST(SweepStudy, ResultsDoNotDependOnTheThreadCount) {
  // The cache of parsed inner studies is shared by the workers: the scheduler on 1 and on 4
  // threads must give exactly the serial results.
  const auto study = parse_study_or_sweep(load(kExample), kExample.string(), kDefaultMaxCases);
  std::vector<studies::CaseOutcome> serial;
  for (std::size_t i = 0; i < study->case_count(); ++i) serial.push_back(study->run_case(i));
  for (const int threads : {1, 4}) {
    std::size_t next = 0;
    RunOptions options;
    options.threads = threads;
    run_cases(*study, options, [&](const FinishedCase& finished) {
      ASSERT_EQ(finished.index, next++);
      EXPECT_EQ(finished.outcome.status, serial[finished.index].status);
      EXPECT_TRUE(same_bits(finished.outcome.metrics, serial[finished.index].metrics))
          << "case " << finished.index << " on " << threads << " threads";
      // The writer's calls, interleaved with the workers'.
      EXPECT_EQ(study->case_parameters(finished.index)[2],
                study->case_resolved(finished.index)["slips"][0].get<double>());
    });
    EXPECT_EQ(next, study->case_count());
  }
}

TEST(SweepStudy, ResultsFileAcceptsTheSweptColumns) {
  // Dataset names must not hold '/': the swept columns are named "sweep.wheel.radius_m", ...
  const auto study = parse_study_or_sweep(
      table4_with(R"({"grid": [{"pointer": "/slips/*", "values": [0.2]},
                               {"pointer": "/soil", "values": ["mit_dry_sand_tuned"]}]})"),
      "h5.json", kDefaultMaxCases);
  const test::ScratchDir scratch;
  const fs::path path = scratch.path() / "sweep_columns.h5";
  results::ResultsHeader header;
  header.study_type = std::string(study->type());
  header.input_path = "h5.json";
  header.input_json = "{}";
  header.resolved_json = study->resolved().dump();
  header.parameter_columns = study->parameter_columns();
  header.label_columns = study->label_columns();
  header.metric_columns = study->metric_columns();
  {
    auto writer = results::ResultsWriter::create(path, header);
    for (std::size_t i = 0; i < study->case_count(); ++i) {
      results::CaseRecord record;
      record.case_id = static_cast<std::int64_t>(i);
      const auto outcome = study->run_case(i);
      record.status = outcome.status;
      record.message = outcome.message;
      record.metrics = outcome.metrics;
      record.parameters = study->case_parameters(i);
      record.labels = study->case_labels(i);
      record.resolved_case_json = study->case_resolved(i).dump();
      writer.append(record);
    }
    writer.close({});
  }
  const results::ResultsFile file = results::read_results(path);
  ASSERT_EQ(file.cases.size(), 7u);
  EXPECT_EQ(file.header.parameter_columns[0].name, "sweep.slips.*");
  EXPECT_EQ(file.header.label_columns[0].name, "sweep.soil");
  EXPECT_EQ(file.cases[3].labels[0], "mit_dry_sand_tuned");
}

TEST(SweepStudy, SweepMustBeAnObject) {
  EXPECT_NE(errors_of(table4_with("[1, 2]")).find("sweep.json: /sweep: expected an object"),
            std::string::npos);
}

TEST(SweepStudy, ZipSweepAdvancesLoadAndWidthTogether) {
  const auto study = parse_study_or_sweep(table4_with(R"({"zip": [[
      {"pointer": "/vertical_load_N", "values": [30, 50, 70]},
      {"pointer": "/wheel/width_m", "values": [0.05, 0.06, 0.07]}]]})"),
                                          "zip.json", kDefaultMaxCases);
  ASSERT_EQ(study->case_count(), 21u);
  for (std::size_t i = 0; i < 21; ++i) {
    const Json c = study->case_resolved(i);
    const double load_N = c["vertical_load_N"].get<double>();
    EXPECT_DOUBLE_EQ(c["wheel"]["width_m"].get<double>(), 0.05 + (load_N - 30.0) / 20.0 * 0.01);
    EXPECT_EQ(study->case_parameters(i)[0], load_N);
    const auto outcome = study->run_case(i);
    ASSERT_EQ(outcome.status, CaseStatus::ok) << outcome.message;
    // The inner force balance carries the swept load.
    EXPECT_NEAR(outcome.metrics[metric(SingleWheelMetric::normal_force_N)], load_N, 1e-3 * load_N);
  }
}

TEST(SweepStudy, WildcardSetsEverySlip) {
  const auto study = parse_study_or_sweep(
      table4_with(R"({"grid": [{"pointer": "/slips/*", "values": [0.2, 0.3]}]})"), "w.json",
      kDefaultMaxCases);
  ASSERT_EQ(study->case_count(), 14u);
  for (std::size_t i = 0; i < 14; ++i) {
    EXPECT_EQ(study->case_parameters(i)[1], i < 7 ? 0.2 : 0.3);  // the inner slip column
  }
  EXPECT_EQ(study->parameter_columns()[0].name, "sweep.slips.*");
}

TEST(SweepStudy, RandomSweepOfARealStudy) {
  const auto study = parse_study_or_sweep(table4_with(R"({"random": {"count": 6, "seed": 11,
      "axes": [{"pointer": "/vertical_load_N", "min": 30, "max": 70},
               {"pointer": "/wheel/radius_m", "min": 0.08, "max": 0.12}]}})"),
                                          "r.json", kDefaultMaxCases);
  ASSERT_EQ(study->case_count(), 42u);
  for (std::size_t i = 0; i < study->case_count(); i += 7) {
    const std::vector<double> p = study->case_parameters(i);
    EXPECT_GE(p[0], 30.0);
    EXPECT_LE(p[0], 70.0);
    EXPECT_EQ(p[0], p[5]);  // the inner vertical_load_N column is the sampled load
    EXPECT_GE(p[1], 0.08);
    EXPECT_LE(p[1], 0.12);
    EXPECT_EQ(study->run_case(i).status, CaseStatus::ok);
  }
}

TEST(SweepStudy, InvalidPointsAreNamedWithTheirValues) {
  const std::string e = errors_of(table4_with(R"({"grid": [
      {"pointer": "/wheel/radius_m", "values": [0.1, -1, 0.12]},
      {"pointer": "/soil", "values": ["mit_dry_sand_tuned", "cloddy", "moon_dust"]}]})"));
  EXPECT_NE(e.find("sweep.json: /wheel/radius_m (sweep point 3: /wheel/radius_m = -1, /soil = "
                   "\"mit_dry_sand_tuned\"; and 2 more points): expected a number in [0.01, 5] [m], found -1"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("sweep.json: /soil (sweep point 2: /wheel/radius_m = 0.1, /soil = "
                   "\"moon_dust\"; and 2 more points): expected the name of a built-in soil"),
            std::string::npos)
      << e;
}

TEST(SweepStudy, AnErrorOfTheBaseIsReportedOnceForAllPoints) {
  Json document = table4_with(R"({"grid": [{"pointer": "/wheel/radius_m", "values": [0.1, 0.2]}]})");
  document["vertical_load_N"] = -5;
  const std::string e = errors_of(document);
  EXPECT_NE(e.find("/vertical_load_N (every one of the 2 sweep points): expected a number > 0 [N]"),
            std::string::npos)
      << e;
  EXPECT_EQ(std::count(e.begin(), e.end(), '\n'), 1);
}

TEST(SweepStudy, TooManyCasesAreRefused) {
  const Json document = load(kExample);
  // 24 points x 7 slips: refused after the points are counted exactly.
  EXPECT_NE(errors_of(document, 100).find("sweep.json: /sweep: expected at most 100 cases (raise "
                                          "--max-cases or split the sweep with --shard), found "
                                          "168 cases (24 sweep points)"),
            std::string::npos);
  // More points than the limit: refused before any point is expanded.
  EXPECT_NE(errors_of(document, 10).find("found at least 24 cases (24 sweep points)"),
            std::string::npos);
  EXPECT_EQ(errors_of(document, 168), "");
  // A plain study is held to the limit too.
  EXPECT_NE(errors_of(load(fs::path(ROVERLAB_SOURCE_DIR) / "studies/examples/single_wheel_table4.json"), 3)
                .find("sweep.json: (document): expected at most 3 cases"),
            std::string::npos);
  // Beyond 64 bits.
  EXPECT_NE(errors_of(table4_with(R"({"grid": [{"pointer": "/vertical_load_N", "values": [1, 2]}],
      "random": {"count": 18446744073709551615, "axes": [{"pointer": "/wheel/radius_m", "min": 0.1, "max": 0.2}]}})"))
                .find("overflows 64 bits"),
            std::string::npos);
}

// --- the bad sweep files ---------------------------------------------------------------------

TEST(BadSweeps, EveryFileIsRejectedWithItsExpectedMessages) {
  const int files = test::check_expected_files(
      fs::path(ROVERLAB_SOURCE_DIR) / "tests/data/bad_sweeps", [](const fs::path& path) {
        std::string all;
        try {
          (void)parse_study_or_sweep(load(path), path.string(), kDefaultMaxCases);
          ADD_FAILURE() << "accepted";
        } catch (const InputErrors& errors) {
          for (const auto& e : errors.errors()) all += e.format() + "\n";
        }
        return all;
      });
  EXPECT_GE(files, 12);
}

// --- memory of a large sweep -----------------------------------------------------------------

// Resident set size of this process [bytes], or 0 where /proc is not available.
std::size_t resident_bytes() {
  std::ifstream statm("/proc/self/statm");
  std::size_t pages_total = 0, pages_resident = 0;
  if (!(statm >> pages_total >> pages_resident)) return 0;
  return pages_resident * 4096;
}

// A grid of a0 x a1 x loads on a custom soil: every a0 and every a1 value is valid with the
// other's first value, but a0 = 0.7 with a1 = 0.4 breaks a0 + a1 <= 1 (a cross-check of two
// swept keys). `loads` values of the load axis make the sweep 4 x loads points.
Json combination_sweep(int loads) {
  Json document = table4_with("{}");
  document["soil"] = {{"base", "mit_dry_sand_tuned"}, {"a0", 0.4}, {"a1", 0.3}};
  document["slips"] = Json::array({0.2});
  Json values = Json::array();
  for (int k = 0; k < loads; ++k) values.push_back(20.0 + 0.001 * k);
  document["sweep"] = {{"grid", Json::array({{{"pointer", "/soil/a0"}, {"values", {0.4, 0.7}}},
                                             {{"pointer", "/soil/a1"}, {"values", {0.3, 0.4}}},
                                             {{"pointer", "/vertical_load_N"}, {"values", values}}})}};
  return document;
}

TEST(SweepStudy, EveryPointIsValidatedUpToTheLimit) {
  // 4 x 25000 = 100 000 points: each parsed, so the bad combination is refused up front.
  const std::string errors = errors_of(combination_sweep(25000), kDefaultMaxCases);
  EXPECT_NE(errors.find("/soil/a1 (sweep point 75000: /soil/a0 = 0.7, /soil/a1 = 0.4"),
            std::string::npos)
      << errors;
  EXPECT_NE(errors.find("and 24999 more points"), std::string::npos) << errors;
}

TEST(SweepStudy, BeyondTheLimitEveryAxisValueIsValidatedAndBadCombinationsAreRecorded) {
  // 4 x 25001 points: one beyond kValidateEveryPointUpTo. Axis values are checked once each;
  // the bad combination is not a value of its own, so it is found when its cases run.
  ASSERT_GT(4u * 25001u, kValidateEveryPointUpTo);
  const auto study = parse_study_or_sweep(combination_sweep(25001), "big.json", kNoCaseLimit);
  const SweepStudy& sweep = as_sweep(*study);
  ASSERT_EQ(sweep.case_count(), 4u * 25001u);
  EXPECT_EQ(sweep.memory_bytes(), 0u);
  const std::size_t bad = 3 * 25001;  // a0 = 0.7, a1 = 0.4, the first load
  EXPECT_EQ(sweep.point_of_case(bad), bad);
  const studies::CaseOutcome outcome = sweep.run_case(bad);
  EXPECT_EQ(outcome.status, CaseStatus::failed_bad_spec);
  EXPECT_NE(outcome.message.find("invalid sweep point 75003"), std::string::npos) << outcome.message;
  EXPECT_NE(outcome.message.find("/soil/a1"), std::string::npos) << outcome.message;
  ASSERT_EQ(outcome.metrics.size(), sweep.metric_columns().size());
  EXPECT_TRUE(std::isnan(outcome.metrics[0]));
  // Its swept values are still reported; the inner columns are NaN / empty.
  const std::vector<double> p = sweep.case_parameters(bad);
  ASSERT_EQ(p.size(), sweep.parameter_columns().size());
  EXPECT_EQ(p[0], 0.7);
  EXPECT_EQ(p[1], 0.4);
  EXPECT_TRUE(std::isnan(p[3]));
  EXPECT_EQ(sweep.case_labels(bad).size(), sweep.label_columns().size());
  EXPECT_TRUE(sweep.case_resolved(bad).contains("invalid_sweep_point"));
  // A valid point next to it runs.
  EXPECT_EQ(sweep.run_case(2 * 25001).status, CaseStatus::ok);
  // An axis value invalid on its own is still refused before anything runs.
  Json document = combination_sweep(25001);
  document["sweep"]["grid"][1]["values"] = {0.3, 0.5};  // a1 = 0.5 > a0 = 0.4
  const std::string errors = errors_of(document, kNoCaseLimit);
  EXPECT_NE(errors.find("/soil/a1 (sweep point 25001: /soil/a0 = 0.4, /soil/a1 = 0.5"),
            std::string::npos)
      << errors;
}

TEST(SweepStudy, BeyondTheLimitUnequalCaseCountsAreRefused) {
  Json document = combination_sweep(25001);
  document["sweep"]["grid"][1] = {{"pointer", "/slips"}, {"values", {{0.2}, {0.2, 0.3}}}};
  const std::string errors = errors_of(document, kNoCaseLimit);
  EXPECT_NE(errors.find("sweep.json: /sweep: expected the same number of cases at every sweep "
                        "point"),
            std::string::npos)
      << errors;
  EXPECT_NE(errors.find("with 2 cases"), std::string::npos) << errors;
}

TEST(SweepStudy, UnequalCaseCountsUseAnOffsetTable) {
  Json document = table4_with(R"({"grid": [{"pointer": "/slips", "values": [[0.1], [0.1, 0.2, 0.3], [0.4, 0.5]]}]})");
  const auto study = parse_study_or_sweep(document, "sweep.json", kDefaultMaxCases);
  const SweepStudy& sweep = as_sweep(*study);
  ASSERT_EQ(sweep.case_count(), 6u);
  EXPECT_EQ(sweep.memory_bytes(), 4 * sizeof(std::uint64_t));
  const std::size_t points[] = {0, 1, 1, 1, 2, 2};
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(sweep.point_of_case(i), points[i]) << i;
  EXPECT_EQ(sweep.first_case_of_point(2), 4u);
  EXPECT_EQ(sweep.case_parameters(5)[0], 0.5);  // the slip (the swept lists are labels)
}

TEST(SweepStudy, HundredThousandPointsCostBytesPerPoint) {
  // 1000 loads x 100 radii, one slip each: 100 000 points and cases, parsed, never run.
  constexpr std::size_t kPoints = 100000;
  Json loads = Json::array(), radii = Json::array();
  for (int k = 0; k < 1000; ++k) loads.push_back(20.0 + 0.05 * k);
  for (int k = 0; k < 100; ++k) radii.push_back(0.08 + 0.0004 * k);
  Json document = table4_with("{}");
  document["slips"] = Json::array({0.2});
  document["sweep"] = {{"grid", Json::array({{{"pointer", "/vertical_load_N"}, {"values", loads}},
                                             {{"pointer", "/wheel/radius_m"}, {"values", radii}}})}};

  const std::size_t before = resident_bytes();
  const auto start = std::chrono::steady_clock::now();
  const auto study = parse_study_or_sweep(document, "big.json", kDefaultMaxCases);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::size_t after = resident_bytes();
  const SweepStudy& sweep = as_sweep(*study);
  ASSERT_EQ(sweep.point_count(), kPoints);
  ASSERT_EQ(sweep.case_count(), kPoints);
  EXPECT_EQ(sweep.case_parameters(kPoints - 1)[0], loads.back());

  // Every point has one case: no per-point storage at all (the offsets are arithmetic).
  EXPECT_EQ(sweep.memory_bytes(), 0u);
  // The whole process grew by far less than one parsed study per point would take; a
  // generous bound (40 bytes per point) allows for allocator slack.
  const std::size_t growth = after > before ? after - before : 0;
  std::cout << "[ sweep    ] 100000 points: memory_bytes " << sweep.memory_bytes()
            << ", resident growth " << growth << " bytes (" << growth / kPoints
            << " per point), parse and validation " << seconds << " s\n";
  EXPECT_LT(growth, 40 * kPoints);

  // One more beyond the default limit is refused.
  document["slips"] = Json::array({0.2, 0.3});
  document["sweep"]["grid"][1]["values"] = Json::array({0.1});
  document["sweep"]["grid"][0]["values"] = loads;
  EXPECT_NE(errors_of(document, 1999).find("found 2000 cases (1000 sweep points)"),
            std::string::npos);
}

TEST(ShardCases, AreTheShardMinusTheDoneIdsInOrder) {
  constexpr std::size_t kCases = 50;
  const std::vector<std::vector<std::size_t>> done_sets = {
      {}, {0, 1, 2, 3, 4, 5}, {0, 3, 6, 9, 12, 15, 48}, {49}, {7, 8, 9, 10, 11, 12, 13, 14}};
  for (int n = 1; n <= 4; ++n) {
    for (int k = 1; k <= n; ++k) {
      for (const auto& done : done_sets) {
        RunOptions options;
        options.shard_index = k;
        options.shard_count = n;
        options.done_ids = done;
        std::vector<std::size_t> expected;
        for (std::size_t id = 0; id < kCases; ++id) {
          const bool in_shard = id % static_cast<std::size_t>(n) == static_cast<std::size_t>(k - 1);
          if (in_shard && std::find(done.begin(), done.end(), id) == done.end()) {
            expected.push_back(id);
          }
        }
        const ShardCases cases(kCases, options);
        ASSERT_EQ(cases.count(), expected.size()) << k << "/" << n;
        for (std::size_t i = 0; i < expected.size(); ++i) {
          ASSERT_EQ(cases.id(i), expected[i]) << k << "/" << n << " case " << i;
        }
        EXPECT_EQ(shard_cases(kCases, options), expected);
        EXPECT_EQ(shard_case_count(kCases, options), expected.size());
      }
    }
  }
}

}  // namespace
}  // namespace roverlab::sweep
