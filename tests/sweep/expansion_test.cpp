// Sweep expansion: point order (grid, zip, random), the Latin hypercube, wildcards, names as
// values, and the validation of the "sweep" member against the base document.
#include "sweep/expansion.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace roverlab::sweep {
namespace {

using input::InputErrors;

SweepSpec read(const std::string& text) {
  std::optional<SweepSpec> spec = read_sweep(Json::parse(text), "test.json");
  if (!spec) throw std::runtime_error("no sweep member");
  return std::move(*spec);
}

// All formatted errors of reading `text`, one per line ("" if it reads).
std::string errors_of(const std::string& text) {
  try {
    (void)read_sweep(Json::parse(text), "test.json");
  } catch (const InputErrors& errors) {
    std::string all;
    for (const auto& e : errors.errors()) all += e.format() + "\n";
    return all;
  }
  return "";
}

constexpr const char* kBase = R"("a": 1, "b": "x", "c": {"d": 2.5}, "list": [1, 2, 3])";

std::string with_sweep(const std::string& sweep) {
  return std::string("{") + kBase + R"(, "sweep": )" + sweep + "}";
}

TEST(ReadSweep, DocumentWithoutSweepGivesNothing) {
  EXPECT_FALSE(read_sweep(Json::parse(std::string("{") + kBase + "}"), "t.json").has_value());
}

TEST(ReadSweep, BaseDocumentIsTheDocumentWithoutSweep) {
  const SweepSpec spec = read(with_sweep(R"({"grid": [{"pointer": "/a", "values": [1, 2]}]})"));
  EXPECT_FALSE(spec.base.contains("sweep"));
  EXPECT_EQ(spec.base["c"]["d"], 2.5);
}

TEST(Expansion, GridIsTheProductWithTheLastAxisFastest) {
  const SweepExpansion sweep(read(with_sweep(R"({"grid": [
      {"pointer": "/a", "values": [1, 2, 3]},
      {"pointer": "/b", "values": ["x", "y"]}]})")));
  ASSERT_EQ(sweep.size(), 6u);
  const std::vector<std::pair<int, std::string>> expected = {
      {1, "x"}, {1, "y"}, {2, "x"}, {2, "y"}, {3, "x"}, {3, "y"}};
  for (std::size_t j = 0; j < sweep.size(); ++j) {
    const Json doc = sweep.document(j);
    EXPECT_EQ(doc["a"], expected[j].first) << j;
    EXPECT_EQ(doc["b"], expected[j].second) << j;
    EXPECT_EQ(doc["c"]["d"], 2.5);  // untouched
  }
}

TEST(Expansion, ZipAxesAdvanceInLockstepInsideTheGrid) {
  const SweepExpansion sweep(read(with_sweep(R"({
      "grid": [{"pointer": "/b", "values": ["x", "y"]}],
      "zip": [[{"pointer": "/a", "values": [1, 2, 3]},
               {"pointer": "/c/d", "values": [10, 20, 30]}]]})")));
  ASSERT_EQ(sweep.size(), 6u);
  for (std::size_t j = 0; j < sweep.size(); ++j) {
    const Json doc = sweep.document(j);
    EXPECT_EQ(doc["b"], j < 3 ? "x" : "y");
    const int step = static_cast<int>(j % 3) + 1;
    EXPECT_EQ(doc["a"], step);
    EXPECT_EQ(doc["c"]["d"], 10 * step);
  }
}

TEST(Expansion, ZipGroupsMultiplyAndTheLaterGroupIsFaster) {
  const SweepExpansion sweep(read(with_sweep(R"({"zip": [
      [{"pointer": "/a", "values": [1, 2]}, {"pointer": "/b", "values": ["p", "q"]}],
      [{"pointer": "/c/d", "values": [7, 8, 9]}]]})")));
  ASSERT_EQ(sweep.size(), 6u);
  EXPECT_EQ(sweep.document(0)["a"], 1);
  EXPECT_EQ(sweep.document(0)["b"], "p");
  EXPECT_EQ(sweep.document(1)["c"]["d"], 8);
  EXPECT_EQ(sweep.document(3)["a"], 2);
  EXPECT_EQ(sweep.document(3)["b"], "q");
  EXPECT_EQ(sweep.document(3)["c"]["d"], 7);
}

TEST(Expansion, RandomSampleIndexIsFastest) {
  const SweepExpansion sweep(read(with_sweep(R"({
      "grid": [{"pointer": "/a", "values": [1, 2]}],
      "random": {"count": 4, "seed": 3, "axes": [{"pointer": "/c/d", "min": 0, "max": 1}]}})")));
  ASSERT_EQ(sweep.size(), 8u);
  for (std::size_t j = 0; j < 8; ++j) {
    EXPECT_EQ(sweep.document(j)["a"], j < 4 ? 1 : 2);
    // The same four samples under each grid value.
    EXPECT_EQ(sweep.document(j)["c"]["d"], sweep.document(j % 4)["c"]["d"]);
  }
}

TEST(Expansion, ValuesAndColumnsNameEverySweptPointer) {
  const SweepExpansion sweep(read(with_sweep(R"({
      "grid": [{"pointer": "/c/d", "values": [1.5]}, {"pointer": "/b", "values": ["y"]}],
      "random": {"count": 2, "axes": [{"pointer": "/a", "min": 0, "max": 1}]}})")));
  ASSERT_EQ(sweep.columns().size(), 3u);
  EXPECT_EQ(sweep.columns()[0].pointer, "/c/d");
  EXPECT_EQ(sweep.columns()[0].name, "sweep.c.d");
  EXPECT_TRUE(sweep.columns()[0].numeric);
  EXPECT_EQ(sweep.columns()[1].name, "sweep.b");
  EXPECT_FALSE(sweep.columns()[1].numeric);
  EXPECT_EQ(sweep.columns()[1].unit, "");
  EXPECT_TRUE(sweep.columns()[2].numeric);
  const std::vector<Json> values = sweep.values(1);
  EXPECT_EQ(values[0], 1.5);
  EXPECT_EQ(values[1], "y");
  EXPECT_EQ(values[2], sweep.document(1)["a"]);
  EXPECT_EQ(sweep.parameters(1).size(), 2u);
  EXPECT_EQ(sweep.labels(1), std::vector<std::string>{"y"});
  EXPECT_EQ(sweep.describe(0).substr(0, 20), "/c/d = 1.5, /b = \"y\"");
}

TEST(Expansion, UnitsComeFromTheKeySuffix) {
  const SweepExpansion sweep(read(R"({"wheel": {"radius_m": 0.1, "grousers": {"count": 1}},
      "vertical_load_N": 5, "slip_angle_deg": [0, 1], "soil": {"k_c": 1},
      "sweep": {"grid": [{"pointer": "/wheel/radius_m", "values": [0.1]},
                         {"pointer": "/wheel/grousers/count", "values": [2]},
                         {"pointer": "/vertical_load_N", "values": [6]},
                         {"pointer": "/slip_angle_deg/*", "values": [3]},
                         {"pointer": "/soil/k_c", "values": [2]}]}})"));
  const auto& c = sweep.columns();
  EXPECT_EQ(c[0].unit, "m");
  EXPECT_EQ(c[1].unit, "-");
  EXPECT_EQ(c[2].unit, "N");
  EXPECT_EQ(c[3].unit, "deg");
  EXPECT_EQ(c[3].name, "sweep.slip_angle_deg.*");
  EXPECT_EQ(c[4].unit, "N/m^(n+1)");
}

TEST(Expansion, WildcardAppliesTheValueToEveryElement) {
  const SweepExpansion sweep(read(R"({"wheels": [{"radius_m": 0.1}, {"radius_m": 0.1},
      {"radius_m": 0.1, "extra": true}],
      "sweep": {"grid": [{"pointer": "/wheels/*/radius_m", "values": [0.2, 0.3]}]}})"));
  ASSERT_EQ(sweep.size(), 2u);
  ASSERT_EQ(sweep.spec().grid[0].targets.size(), 3u);
  for (std::size_t j = 0; j < 2; ++j) {
    const Json doc = sweep.document(j);
    for (const Json& wheel : doc["wheels"]) EXPECT_EQ(wheel["radius_m"], j == 0 ? 0.2 : 0.3);
    EXPECT_TRUE(doc["wheels"][2]["extra"]);
  }
  EXPECT_EQ(sweep.columns()[0].name, "sweep.wheels.*.radius_m");
  EXPECT_EQ(sweep.columns()[0].unit, "m");
}

TEST(Expansion, WildcardWorksForRandomAxesToo) {
  const SweepExpansion sweep(read(R"({"list": [1, 2, 3],
      "sweep": {"random": {"count": 5, "seed": 1,
                           "axes": [{"pointer": "/list/*", "min": 10, "max": 20}]}}})"));
  for (std::size_t j = 0; j < sweep.size(); ++j) {
    const Json doc = sweep.document(j);
    EXPECT_EQ(doc["list"][0], doc["list"][2]);
    EXPECT_GE(doc["list"][1].get<double>(), 10.0);
    EXPECT_LE(doc["list"][1].get<double>(), 20.0);
  }
}

TEST(Expansion, BuiltinSoilNamesReplaceASoilObjectAndViceVersa) {
  const SweepExpansion sweep(read(R"({"soil": {"base": "cloddy", "n": 1.0},
      "sweep": {"grid": [{"pointer": "/soil",
                          "values": ["mit_dry_sand_tuned", {"base": "cloddy", "n": 0.9}]}]}})"));
  EXPECT_EQ(sweep.document(0)["soil"], "mit_dry_sand_tuned");
  EXPECT_EQ(sweep.document(1)["soil"]["n"], 0.9);
  EXPECT_FALSE(sweep.columns()[0].numeric);
  EXPECT_EQ(sweep.labels(0)[0], "mit_dry_sand_tuned");
  EXPECT_EQ(sweep.labels(1)[0], R"({"base":"cloddy","n":0.9})");
  // And a soil object where the base names a built-in soil.
  EXPECT_EQ(errors_of(R"({"soil": "cloddy", "sweep": {"grid": [{"pointer": "/soil",
      "values": [{"base": "cloddy"}, "mit_dry_sand_tuned"]}]}})"), "");
}

TEST(Expansion, IndexedArrayElementsCanBeSweptAlone) {
  const SweepExpansion sweep(read(with_sweep(R"({"grid": [{"pointer": "/list/1", "values": [7]}]})")));
  EXPECT_EQ(sweep.document(0)["list"], Json::parse("[1, 7, 3]"));
}

TEST(PointCount, IsTheProductOfAxisSizesWithoutExpanding) {
  const SweepSpec spec = read(with_sweep(R"({
      "grid": [{"pointer": "/a", "values": [1, 2, 3]}],
      "zip": [[{"pointer": "/b", "values": ["x", "y"]}]],
      "random": {"count": 1000000000000, "axes": [{"pointer": "/c/d", "min": 0, "max": 1}]}})"));
  ASSERT_TRUE(spec.point_count().has_value());
  EXPECT_EQ(*spec.point_count(), 6'000'000'000'000u);
}

TEST(PointCount, OverflowOf64BitsIsDetected) {
  const SweepSpec spec = read(with_sweep(R"({
      "grid": [{"pointer": "/a", "values": [1, 2, 3]}],
      "random": {"count": 9223372036854775808, "axes": [{"pointer": "/c/d", "min": 0, "max": 1}]}})"));
  EXPECT_FALSE(spec.point_count().has_value());
  EXPECT_THROW(SweepExpansion{spec}, std::length_error);
}

// --- the Latin hypercube ----------------------------------------------------------------------

TEST(LatinHypercube, Mt19937_64IsTheStandardsEngine) {
  // [rand.predef]: the 10000th consecutive output of a default-constructed mt19937_64.
  std::mt19937_64 engine;
  engine.discard(9999);
  EXPECT_EQ(engine(), 9981545732273789042ull);
}

TEST(LatinHypercube, EachStratumIsHitExactlyOncePerAxis) {
  for (const std::uint64_t count : {1ull, 2ull, 7ull, 100ull, 1000ull}) {
    constexpr std::size_t kDims = 3;
    const std::vector<double> samples = latin_hypercube(count, kDims, 12345);
    ASSERT_EQ(samples.size(), count * kDims);
    for (std::size_t d = 0; d < kDims; ++d) {
      std::set<std::uint64_t> strata;
      for (std::size_t i = 0; i < count; ++i) {
        const double t = samples[i * kDims + d];
        ASSERT_GE(t, 0.0);
        ASSERT_LT(t, 1.0);
        strata.insert(static_cast<std::uint64_t>(std::floor(t * static_cast<double>(count))));
      }
      EXPECT_EQ(strata.size(), count) << "count " << count << ", axis " << d;
    }
  }
}

TEST(LatinHypercube, IsReproducibleFromTheSeed) {
  EXPECT_EQ(latin_hypercube(50, 2, 7), latin_hypercube(50, 2, 7));
  EXPECT_NE(latin_hypercube(50, 2, 7), latin_hypercube(50, 2, 8));
  // Axes are not copies of each other.
  const std::vector<double> s = latin_hypercube(50, 2, 7);
  bool differ = false;
  for (std::size_t i = 0; i < 50; ++i) differ = differ || s[2 * i] != s[2 * i + 1];
  EXPECT_TRUE(differ);
}

TEST(LatinHypercube, SamplesArePinnedOnEveryPlatform) {
  // Golden values of this implementation (mt19937_64 is standard; the conversions are ours):
  // a change here changes every random sweep ever run.
  const std::vector<double> s = latin_hypercube(4, 2, 2024);
  const std::vector<double> golden = {0.083574295239622148, 0.89177372420091028,
                                     0.75154857514542051, 0.15066520030178165,
                                     0.28505163312288079, 0.73349484614125604,
                                     0.73411268509633021, 0.43629794976537573};
  ASSERT_EQ(s.size(), golden.size());
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_EQ(s[i], golden[i]) << i;
}

TEST(Expansion, RandomAxisIsStratifiedOverMinMax) {
  constexpr std::uint64_t kCount = 64;
  const SweepExpansion sweep(read(with_sweep(R"({"random": {"count": 64, "seed": 99, "axes": [
      {"pointer": "/a", "min": -2, "max": 6}, {"pointer": "/c/d", "min": 0.5, "max": 0.75}]}})")));
  ASSERT_EQ(sweep.size(), kCount);
  std::set<int> strata_a, strata_d;
  for (std::size_t j = 0; j < kCount; ++j) {
    const Json doc = sweep.document(j);
    const double a = doc["a"].get<double>();
    const double d = doc["c"]["d"].get<double>();
    ASSERT_GE(a, -2.0);
    ASSERT_LE(a, 6.0);
    strata_a.insert(static_cast<int>(std::floor((a + 2.0) / 8.0 * kCount)));
    strata_d.insert(static_cast<int>(std::floor((d - 0.5) / 0.25 * kCount)));
  }
  EXPECT_EQ(strata_a.size(), kCount);
  EXPECT_EQ(strata_d.size(), kCount);
  // The same seed gives the same documents.
  const SweepExpansion again(read(with_sweep(R"({"random": {"count": 64, "seed": 99, "axes": [
      {"pointer": "/a", "min": -2, "max": 6}, {"pointer": "/c/d", "min": 0.5, "max": 0.75}]}})")));
  for (std::size_t j = 0; j < kCount; ++j) EXPECT_EQ(sweep.document(j), again.document(j));
}

TEST(Expansion, RandomAxisOverTheWholeDoubleRangeDoesNotOverflow) {
  // max - min = 2e308 overflows; the samples must still fill [min, max] stratum by stratum.
  constexpr std::uint64_t kCount = 16;
  const SweepExpansion sweep(read(with_sweep(R"({"random": {"count": 16, "seed": 3, "axes": [
      {"pointer": "/a", "min": -1e308, "max": 1e308}]}})")));
  ASSERT_EQ(sweep.size(), kCount);
  std::set<int> strata;
  for (std::size_t j = 0; j < kCount; ++j) {
    const double a = sweep.document(j)["a"].get<double>();
    ASSERT_TRUE(std::isfinite(a)) << j;
    ASSERT_GE(a, -1e308);
    ASSERT_LE(a, 1e308);
    strata.insert(static_cast<int>(std::floor((a / 1e308 + 1.0) * 0.5 * kCount)));
  }
  EXPECT_EQ(strata.size(), kCount);  // not all at one end (each stratum once)
}

TEST(Expansion, AxisValuePointsHoldEveryAxisValueOnce) {
  // grid 3 x zip 2 x random 4: radices (3, 2, 4), strides (8, 4, 1).
  const SweepExpansion sweep(read(with_sweep(R"({"grid": [{"pointer": "/a", "values": [1, 2, 3]}],
      "zip": [[{"pointer": "/b", "values": ["x", "y"]}]],
      "random": {"count": 4, "axes": [{"pointer": "/c/d", "min": 0, "max": 1}]}})")));
  ASSERT_EQ(sweep.size(), 24u);
  EXPECT_EQ(sweep.axis_value_points(4), (std::vector<std::size_t>{0, 1, 2, 3, 4, 8, 16}));
  // Beyond max_samples: the samples with the smallest and largest value only.
  const std::vector<std::size_t> few = sweep.axis_value_points(3);
  double lowest = 1.0, highest = 0.0;
  for (std::size_t s = 0; s < 4; ++s) {
    lowest = std::min(lowest, sweep.document(s)["c"]["d"].get<double>());
    highest = std::max(highest, sweep.document(s)["c"]["d"].get<double>());
  }
  std::vector<double> sampled;
  for (const std::size_t j : few) {
    if (j < 4) sampled.push_back(sweep.document(j)["c"]["d"].get<double>());
  }
  EXPECT_NE(std::find(sampled.begin(), sampled.end(), lowest), sampled.end());
  EXPECT_NE(std::find(sampled.begin(), sampled.end(), highest), sampled.end());
  EXPECT_LE(few.size(), 1u + 2u + 2u + 1u);
}

// --- validation ---------------------------------------------------------------------------------

TEST(ReadSweep, UnknownPointerNamesTheMissingMemberAndTheValidOnes) {
  const std::string e = errors_of(with_sweep(R"({"grid": [{"pointer": "/c/e", "values": [1]}]})"));
  EXPECT_NE(e.find("test.json: /sweep/grid/0/pointer: expected a JSON Pointer to an existing "
                   "value of the study"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find(R"(found the string "/c/e" (/c has no member "e"; its members are "d"))"),
            std::string::npos)
      << e;
}

TEST(ReadSweep, BadIndexesAndWildcardsAreReported) {
  EXPECT_NE(errors_of(with_sweep(R"({"grid": [{"pointer": "/list/3", "values": [1]}]})"))
                .find("/list is an array of 3 elements: the token must be an index 0..2 or \"*\""),
            std::string::npos);
  EXPECT_NE(errors_of(with_sweep(R"({"grid": [{"pointer": "/c/*", "values": [1]}]})"))
                .find("\"*\" names every element of an array"),
            std::string::npos);
  EXPECT_NE(errors_of(R"({"l": [], "sweep": {"grid": [{"pointer": "/l/*", "values": [1]}]}})")
                .find("/l is an empty array"),
            std::string::npos);
  EXPECT_NE(errors_of(with_sweep(R"({"grid": [{"pointer": "/a/b", "values": [1]}]})"))
                .find("/a is a number 1, which has no member \"b\""),
            std::string::npos);
}

TEST(ReadSweep, PointerSyntaxIsChecked) {
  EXPECT_NE(errors_of(with_sweep(R"({"grid": [{"pointer": "a", "values": [1]}]})"))
                .find("(a pointer starts with \"/\")"),
            std::string::npos);
  EXPECT_NE(errors_of(with_sweep(R"({"grid": [{"pointer": "", "values": [1]}]})"))
                .find("the whole document"),
            std::string::npos);
  EXPECT_NE(errors_of(with_sweep(R"({"grid": [{"pointer": "/a~2", "values": [1]}]})"))
                .find("\"~\" must be followed by 0 or 1"),
            std::string::npos);
  EXPECT_NE(errors_of(with_sweep(R"({"grid": [{"pointer": "/sweep/grid", "values": [1]}]})"))
                .find("cannot sweep its own"),
            std::string::npos);
}

TEST(ReadSweep, ValuesMustHaveTheTypeOfTheValueTheyReplace) {
  const std::string e =
      errors_of(with_sweep(R"({"grid": [{"pointer": "/c/d", "values": [1, "two", true]}]})"));
  EXPECT_NE(e.find("/sweep/grid/0/values/1: expected a number, like the value it replaces at "
                   "/c/d (2.5), found the string \"two\""),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("/sweep/grid/0/values/2: expected a number"), std::string::npos) << e;
  EXPECT_NE(errors_of(with_sweep(R"({"grid": [{"pointer": "/b", "values": [3]}]})"))
                .find("expected a string, like the value it replaces at /b"),
            std::string::npos);
  // An object is not a name anywhere but at a soil or gait key.
  EXPECT_NE(errors_of(with_sweep(R"({"grid": [{"pointer": "/c", "values": ["x"]}]})"))
                .find("expected an object"),
            std::string::npos);
}

TEST(ReadSweep, EmptyAxesAndUnequalZipGroupsAreErrors) {
  EXPECT_NE(errors_of(with_sweep(R"({"grid": [{"pointer": "/a", "values": []}]})"))
                .find("/sweep/grid/0/values: expected a non-empty array of values, found an array []"),
            std::string::npos);
  EXPECT_NE(errors_of(with_sweep(R"({"grid": [{"pointer": "/a"}]})"))
                .find("/sweep/grid/0/values: expected a non-empty array of values, found nothing"),
            std::string::npos);
  EXPECT_NE(errors_of(with_sweep(R"({"zip": [[{"pointer": "/a", "values": [1, 2]},
                                              {"pointer": "/b", "values": ["x"]}]]})"))
                .find("/sweep/zip/0/1/values: expected 2 values, as many as /sweep/zip/0/0/values "
                      "(zip axes advance together), found 1 value"),
            std::string::npos);
  EXPECT_NE(errors_of(with_sweep(R"({"zip": [[]]})"))
                .find("/sweep/zip/0: expected a non-empty array"),
            std::string::npos);
  EXPECT_NE(errors_of(with_sweep(R"({})")).find("/sweep: expected at least one axis"),
            std::string::npos);
}

TEST(ReadSweep, RandomBlockIsChecked) {
  const std::string count0 = errors_of(with_sweep(
      R"({"random": {"count": 0, "axes": [{"pointer": "/a", "min": 0, "max": 1}]}})"));
  EXPECT_NE(count0.find("/sweep/random/count: expected a whole number of samples >= 1, found 0"),
            std::string::npos)
      << count0;
  EXPECT_NE(errors_of(with_sweep(
                R"({"random": {"count": -3, "axes": [{"pointer": "/a", "min": 0, "max": 1}]}})"))
                .find("found -3"),
            std::string::npos);
  EXPECT_NE(errors_of(with_sweep(
                R"({"random": {"count": 2, "axes": [{"pointer": "/a", "min": 1, "max": 1}]}})"))
                .find("/sweep/random/axes/0/max: expected a number > min (1), found 1"),
            std::string::npos);
  EXPECT_NE(errors_of(with_sweep(
                R"({"random": {"count": 2, "axes": [{"pointer": "/b", "min": 0, "max": 1}]}})"))
                .find("/sweep/random/axes/0/pointer: expected a pointer to a number"),
            std::string::npos);
  EXPECT_NE(errors_of(with_sweep(R"({"random": {"count": 2, "axes": []}})"))
                .find("/sweep/random/axes: expected a non-empty array"),
            std::string::npos);
  EXPECT_NE(errors_of(with_sweep(
                R"({"random": {"count": 2, "seed": -1, "axes": [{"pointer": "/a", "min": 0, "max": 1}]}})"))
                .find("/sweep/random/seed: expected a whole number"),
            std::string::npos);
}

TEST(ReadSweep, AValueSweptByTwoAxesIsAnError) {
  const std::string e = errors_of(with_sweep(R"({"grid": [{"pointer": "/c", "values": [{}]},
      {"pointer": "/c/d", "values": [1]}]})"));
  EXPECT_NE(e.find("/sweep/grid/1/pointer: expected a value swept by one axis only (the axis at "
                   "/sweep/grid/0, \"/c\", already sweeps /c)"),
            std::string::npos)
      << e;
  EXPECT_NE(errors_of(with_sweep(R"({"grid": [{"pointer": "/list/*", "values": [1]}],
      "random": {"count": 2, "axes": [{"pointer": "/list/1", "min": 0, "max": 1}]}})"))
                .find("/sweep/random/axes/0/pointer: expected a value swept by one axis only"),
            std::string::npos);
}

TEST(ReadSweep, UnknownKeysListTheValidOnes) {
  EXPECT_NE(errors_of(with_sweep(R"({"grids": []})"))
                .find("/sweep/grids: expected one of the keys grid, random, zip, found the unknown "
                      "key \"grids\""),
            std::string::npos);
  EXPECT_NE(errors_of(with_sweep(R"({"grid": [{"pointer": "/a", "values": [1], "step": 1}]})"))
                .find("/sweep/grid/0/step: expected one of the keys pointer, values"),
            std::string::npos);
}

TEST(ReadSweep, EveryErrorIsReportedAtOnce) {
  const std::string e = errors_of(with_sweep(R"({
      "grid": [{"pointer": "/nope", "values": [1]}, {"pointer": "/a", "values": []}],
      "zip": [[{"pointer": "/b", "values": [1]}]],
      "random": {"count": 0, "axes": [{"pointer": "/c/d", "min": 2, "max": 1}]}})"));
  for (const char* pointer : {"/sweep/grid/0/pointer", "/sweep/grid/1/values",
                              "/sweep/zip/0/0/values/0", "/sweep/random/count",
                              "/sweep/random/axes/0/max"}) {
    EXPECT_NE(e.find(std::string(": ") + pointer + ": "), std::string::npos) << pointer << "\n" << e;
  }
}

}  // namespace
}  // namespace roverlab::sweep
