// Tests of the plotting library (diagnose/plot/plot.hpp): written figures and heat maps are
// valid PNG files of the requested size whose pixels decode back to the rendered image; output
// is byte-for-byte deterministic; NaN points are skipped and break lines; I/O failures name the
// path; bad input lists every problem; ticks follow the 1-2-5 rule and cover the data; the
// diverging colour scale runs blue-white-red; the embedded font is complete.
#include "diagnose/plot/plot.hpp"

#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "diagnose/plot/font.hpp"
#include "tests/support/scratch_dir.hpp"

namespace roverlab::plot {
namespace {

namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
// Tick values are exact decimals computed as k * mantissa / 10^n; comparing them with
// multiples of the step accumulates a few ulps, far below this fraction of a step.
constexpr double kTickTolerance_steps = 1e-9;

// The eight bytes every PNG file starts with (PNG specification, section 5.2).
constexpr std::array<std::uint8_t, 8> kPngSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};

// A fresh directory per test, removed afterwards.
class PlotTest : public ::testing::Test {
 protected:
  [[nodiscard]] fs::path file(const std::string& name) const { return scratch_.path() / name; }

 private:
  test::ScratchDir scratch_;
};

std::vector<std::uint8_t> read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A PNG file decoded by libpng (simplified API) to 8-bit RGB; nullopt if libpng rejects it.
std::optional<Image> decode_png(const fs::path& path) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (png_image_begin_read_from_file(&png, path.string().c_str()) == 0) return std::nullopt;
  png.format = PNG_FORMAT_RGB;
  Image image;
  image.width_px = static_cast<int>(png.width);
  image.height_px = static_cast<int>(png.height);
  image.rgb.resize(PNG_IMAGE_SIZE(png));
  if (png_image_finish_read(&png, nullptr, image.rgb.data(), 0, nullptr) == 0) {
    png_image_free(&png);
    return std::nullopt;
  }
  return image;
}

bool starts_with_png_signature(const std::vector<std::uint8_t>& bytes) {
  return bytes.size() >= kPngSignature.size() &&
         std::equal(kPngSignature.begin(), kPngSignature.end(), bytes.begin());
}

// Measured points with error bars, a baseline and a model line with a missing point.
Axes channel_panel(const std::string& title, double scale) {
  Axes axes;
  axes.title = title;
  axes.x_label = "slip [-]";
  axes.y_label = "drawbar_pull_N [N]";
  axes.zero_line = true;
  Series measured{"measured", {}, {}, palette_color(6), Series::Style::markers, {}};
  Series baseline{"baseline", {}, {}, palette_color(1), Series::Style::line, {}};
  Series model{"chosen model", {}, {}, palette_color(0), Series::Style::line_and_markers, {}};
  for (int i = 0; i <= 12; ++i) {
    const double slip = -0.1 + 0.075 * i;
    const double force = scale * (1 - std::exp(-4 * slip));
    measured.x.push_back(slip);
    measured.y.push_back(force + 0.05 * scale * std::sin(3.0 * i));
    measured.y_error.push_back(0.04 * scale);
    baseline.x.push_back(slip);
    baseline.y.push_back(0.8 * force);
    model.x.push_back(slip);
    model.y.push_back(i == 6 ? kNaN : force);
  }
  axes.series = {measured, baseline, model};
  return axes;
}

Figure two_panel_figure() {
  Figure figure;
  figure.width_px = 800;
  figure.height_px = 360;
  figure.columns = 2;
  figure.panels = {channel_panel("drawbar pull", 120), channel_panel("torque", 14)};
  return figure;
}

Heatmap residual_map() {
  Heatmap heatmap;
  heatmap.title = "relative residual";
  heatmap.x_label = "slip [-]";
  heatmap.y_label = "vertical_load_N [N]";
  heatmap.colorbar_label = "residual [-]";
  heatmap.x_edges = {0, 0.1, 0.2, 0.4, 0.8};
  heatmap.y_edges = {50, 100, 200};
  heatmap.values = {{0.1, -0.2, kNaN, 0.35}, {-0.05, 0.0, 0.2, -0.4}};
  heatmap.limit = 0.3;
  return heatmap;
}

// --- Files -----------------------------------------------------------------------------------

TEST_F(PlotTest, FigureFileIsPngOfRequestedSizeWithRenderedPixels) {
  const Figure figure = two_panel_figure();
  const fs::path path = file("figure.png");
  write_png(figure, path);
  ASSERT_TRUE(fs::exists(path));
  EXPECT_TRUE(starts_with_png_signature(read_bytes(path)));
  const std::optional<Image> decoded = decode_png(path);
  ASSERT_TRUE(decoded.has_value()) << "libpng cannot decode " << path;
  EXPECT_EQ(decoded->width_px, figure.width_px);
  EXPECT_EQ(decoded->height_px, figure.height_px);
  EXPECT_EQ(decoded->rgb, render(figure).rgb) << "PNG is not a lossless copy of the render";
}

TEST_F(PlotTest, HeatmapFileIsPngOfRequestedSizeWithRenderedPixels) {
  const Heatmap heatmap = residual_map();
  const fs::path path = file("heatmap.png");
  write_heatmap_png(heatmap, 640, 420, path);
  ASSERT_TRUE(fs::exists(path));
  EXPECT_TRUE(starts_with_png_signature(read_bytes(path)));
  const std::optional<Image> decoded = decode_png(path);
  ASSERT_TRUE(decoded.has_value()) << "libpng cannot decode " << path;
  EXPECT_EQ(decoded->width_px, 640);
  EXPECT_EQ(decoded->height_px, 420);
  EXPECT_EQ(decoded->rgb, render_heatmap(heatmap, 640, 420).rgb);
}

TEST_F(PlotTest, SameInputGivesIdenticalBytes) {
  write_png(two_panel_figure(), file("a.png"));
  write_png(two_panel_figure(), file("b.png"));
  EXPECT_EQ(read_bytes(file("a.png")), read_bytes(file("b.png")));
  write_heatmap_png(residual_map(), 500, 300, file("c.png"));
  write_heatmap_png(residual_map(), 500, 300, file("d.png"));
  EXPECT_EQ(read_bytes(file("c.png")), read_bytes(file("d.png")));
  EXPECT_FALSE(read_bytes(file("a.png")).empty());
}

TEST_F(PlotTest, UnwritablePathThrowsWithThePath) {
  const fs::path figure_path = file("no_such_directory") / "figure.png";
  const fs::path heatmap_path = file("no_such_directory") / "heatmap.png";
  try {
    write_png(two_panel_figure(), figure_path);
    ADD_FAILURE() << "write_png to a missing directory did not throw";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find(figure_path.string()), std::string::npos)
        << error.what();
  }
  try {
    write_heatmap_png(residual_map(), 300, 200, heatmap_path);
    ADD_FAILURE() << "write_heatmap_png to a missing directory did not throw";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find(heatmap_path.string()), std::string::npos)
        << error.what();
  }
  EXPECT_FALSE(fs::exists(figure_path));
}

// --- Rendering -------------------------------------------------------------------------------

// Columns of the image holding at least one pixel of exactly this colour.
std::set<int> columns_with(const Image& image, Color color) {
  std::set<int> columns;
  for (int y = 0; y < image.height_px; ++y) {
    for (int x = 0; x < image.width_px; ++x) {
      if (image.pixel(x, y) == color) columns.insert(x);
    }
  }
  return columns;
}

// Number of maximal runs of consecutive columns.
int runs(const std::set<int>& columns) {
  int count = 0, previous = -2;
  for (const int column : columns) {
    if (column != previous + 1) ++count;
    previous = column;
  }
  return count;
}

TEST(PlotRender, NanPointBreaksTheLine) {
  // A flat line through x = 0..10 with y = NaN at x = 5: two pieces, 0..4 and 6..10.
  const Color unique{200, 0, 200};
  Series line{"", {}, {}, unique, Series::Style::line, {}};
  for (int i = 0; i <= 10; ++i) {
    line.x.push_back(i);
    line.y.push_back(i == 5 ? kNaN : 0.5);
  }
  Figure figure;
  figure.panels = {Axes{"", "", "", {line}, std::pair{0.0, 10.0}, std::pair{0.0, 1.0}, false}};
  const std::set<int> columns = columns_with(render(figure), unique);
  ASSERT_FALSE(columns.empty()) << "the line is not drawn";
  EXPECT_EQ(runs(columns), 2) << "the line must break at the NaN point";
  Series joined = line;
  joined.y[5] = 0.5;
  figure.panels[0].series = {joined};
  EXPECT_EQ(runs(columns_with(render(figure), unique)), 1);
}

TEST(PlotRender, NonFiniteValuesDoNotBreakRendering) {
  Axes axes;
  axes.series = {
      Series{"nan x and y",
             {kNaN, 1, 2, kNaN, 4},
             {1, kNaN, 3, 4, 5},
             palette_color(0),
             Series::Style::line_and_markers,
             {0.1, 0.1, kNaN, kInf, 0.2}},
      Series{"all NaN", {kNaN, kNaN}, {kNaN, kNaN}, palette_color(1), Series::Style::line, {}},
      Series{"infinite", {0, 1, 2}, {kInf, -kInf, 1}, palette_color(2), Series::Style::markers, {}},
      Series{"empty", {}, {}, palette_color(3), Series::Style::line, {}},
      Series{"single point", {3}, {2}, palette_color(4), Series::Style::line, {}},
  };
  Figure figure;
  figure.panels = {axes, Axes{"no series at all", "x", "y", {}, {}, {}, true}};
  figure.columns = 2;
  EXPECT_NO_THROW((void)render(figure));
  Heatmap heatmap = residual_map();
  heatmap.values = {{kNaN, kNaN, kNaN, kNaN}, {kNaN, kInf, -kInf, 1e9}};
  EXPECT_NO_THROW((void)render_heatmap(heatmap, 300, 200));
}

TEST(PlotRender, FarOutOfRangePointKeepsTheVisibleDirection) {
  // Between (0, 0.5) and (1, 1e300) on a -1..1 x 0..1 frame the visible part is vertical at
  // x = 0: every line pixel lies within the line width (plus anti-aliasing) of one column,
  // whichever end comes first.
  constexpr int kLineSpread_px = 4;
  const Color unique{200, 0, 200};
  for (const bool far_end_first : {false, true}) {
    Series steep{"", {0, 1}, {0.5, 1e300}, unique, Series::Style::line, {}};
    if (far_end_first) {
      steep.x = {1, 0};
      steep.y = {1e300, 0.5};
    }
    Figure figure;
    figure.panels = {Axes{"", "", "", {steep}, std::pair{-1.0, 1.0}, std::pair{0.0, 1.0}, true}};
    const std::set<int> columns = columns_with(render(figure), unique);
    ASSERT_FALSE(columns.empty()) << "far_end_first " << far_end_first;
    EXPECT_LE(*columns.rbegin() - *columns.begin(), kLineSpread_px)
        << "far_end_first " << far_end_first;
  }
  // Both ends far outside, on opposite sides: no crash.
  Figure figure;
  figure.panels = {Axes{"",
                        "",
                        "",
                        {Series{"", {0, 1}, {-1e300, 1e300}, unique, Series::Style::line, {}}},
                        std::pair{0.0, 1.0},
                        std::pair{0.0, 1.0},
                        true}};
  EXPECT_NO_THROW((void)render(figure));
}

TEST(PlotRender, LargeFigureAndManyPanelsRender) {
  Figure figure;
  figure.width_px = 1600;
  figure.height_px = 1400;
  figure.columns = 3;
  for (int p = 0; p < 7; ++p)
    figure.panels.push_back(channel_panel("panel " + std::to_string(p), 10));
  const Image image = render(figure);
  EXPECT_EQ(image.width_px, 1600);
  EXPECT_EQ(image.height_px, 1400);
  EXPECT_EQ(image.rgb.size(), 1600u * 1400u * 3u);
}

// --- Input checks ----------------------------------------------------------------------------

// The message of the std::invalid_argument thrown by `call`, or "" (and a failure) if none.
template <class Call>
std::string invalid_argument_message(Call&& call) {
  try {
    call();
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  ADD_FAILURE() << "expected std::invalid_argument";
  return "";
}

TEST(PlotInput, BadFigureListsEveryProblem) {
  Figure figure = two_panel_figure();
  figure.columns = 0;
  figure.panels[0].series[0].x.pop_back();
  figure.panels[1].series[0].y_error = {1.0};
  figure.panels[1].series[1].y_error.assign(figure.panels[1].series[1].y.size(), 1.0);
  figure.panels[1].series[1].y_error[2] = -1.0;
  figure.panels[1].y_range = std::pair{1.0, 1.0};
  const std::string message = invalid_argument_message([&] { (void)render(figure); });
  EXPECT_NE(message.find("columns must be >= 1, got 0"), std::string::npos) << message;
  EXPECT_NE(message.find("panel 0 (\"drawbar pull\") series 0 (\"measured\"): x has 12 values "
                         "but y has 13"),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("y_error has 1 values, expected 0 or 13"), std::string::npos) << message;
  EXPECT_NE(message.find("y_error[2] must be >= 0, got -1"), std::string::npos) << message;
  EXPECT_NE(message.find("panel 1 (\"torque\") y_range must be finite with min < max"),
            std::string::npos)
      << message;
}

TEST(PlotInput, ImageSizeAndEmptyFigureAreRejected) {
  Figure figure;
  figure.width_px = 10;
  const std::string message = invalid_argument_message([&] { (void)render(figure); });
  EXPECT_NE(message.find("width_px must be in [64, 8192], got 10"), std::string::npos) << message;
  EXPECT_NE(message.find("panels is empty"), std::string::npos) << message;
  // Room for the frame: 40 panels in one 100 px column leave no plot area.
  Figure crowded;
  crowded.width_px = 100;
  crowded.height_px = 100;
  crowded.panels.assign(40, Axes{});
  EXPECT_NE(invalid_argument_message([&] { (void)render(crowded); }).find("plot frame of"),
            std::string::npos);
}

TEST(PlotInput, BadHeatmapListsEveryProblem) {
  Heatmap heatmap = residual_map();
  heatmap.x_edges = {0, 0.2, 0.1, 0.4, 0.8};
  heatmap.values.push_back({1, 2, 3, 4});
  heatmap.values[0].pop_back();
  heatmap.limit = 0;
  const std::string message =
      invalid_argument_message([&] { (void)render_heatmap(heatmap, 400, 300); });
  EXPECT_NE(message.find("x_edges must be strictly increasing, got 0.2 then 0.1 at index 2"),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("values has 3 rows, expected 2"), std::string::npos) << message;
  EXPECT_NE(message.find("values[0] has 3 columns, expected 4"), std::string::npos) << message;
  EXPECT_NE(message.find("limit must be finite and > 0, got 0"), std::string::npos) << message;
}

// --- Ticks -----------------------------------------------------------------------------------

// Whether step = m * 10^exponent with m in {1, 2, 5}.
bool is_one_two_five(const Ticks& ticks) {
  const double mantissa = ticks.step / std::pow(10.0, ticks.exponent);
  for (const double allowed : {1.0, 2.0, 5.0}) {
    if (std::abs(mantissa - allowed) < 1e-12 * allowed) return true;
  }
  return false;
}

// Values ascend by one step and each is a whole multiple of the step.
void expect_regular(const Ticks& ticks) {
  for (std::size_t i = 0; i < ticks.values.size(); ++i) {
    const double steps = ticks.values[i] / ticks.step;
    EXPECT_NEAR(steps, std::round(steps), kTickTolerance_steps * std::max(1.0, std::abs(steps)))
        << "tick " << ticks.values[i] << " is not a multiple of " << ticks.step;
    if (i > 0) {
      EXPECT_NEAR(ticks.values[i] - ticks.values[i - 1], ticks.step,
                  kTickTolerance_steps * std::max(1.0, std::abs(steps)) * ticks.step);
    }
  }
}

struct Range {
  double min, max;
};

const std::vector<Range> kRanges = {
    {0, 1},     {-164, 141}, {0.013, 0.057}, {1e-7, 3.2e-7}, {-5, -3},      {1234, 98765},
    {0.6, 1.8}, {-0.2, 0.8}, {5, 5},         {0, 0},         {-1e6, 2.5e6}, {0.1, 0.3},
};

TEST(PlotTicks, CoveringTicksAreOneTwoFiveAndCoverTheRange) {
  for (const Range& range : kRanges) {
    for (int max_intervals = 1; max_intervals <= 12; ++max_intervals) {
      SCOPED_TRACE("range [" + std::to_string(range.min) + ", " + std::to_string(range.max) +
                   "], max_intervals " + std::to_string(max_intervals));
      const Ticks ticks = covering_ticks(range.min, range.max, max_intervals);
      ASSERT_GE(ticks.values.size(), 2u);
      EXPECT_TRUE(is_one_two_five(ticks)) << "step " << ticks.step;
      EXPECT_LE(ticks.values.front(), range.min);
      EXPECT_GE(ticks.values.back(), range.max);
      EXPECT_EQ(ticks.min, ticks.values.front());
      EXPECT_EQ(ticks.max, ticks.values.back());
      // Ticks are multiples of the step: zero strictly inside (also 0..0 widened to -1..1)
      // needs two intervals.
      const bool zero_inside =
          (range.min < 0 && range.max > 0) || (range.min == range.max && range.min == 0);
      EXPECT_LE(static_cast<int>(ticks.values.size()) - 1,
                zero_inside ? std::max(2, max_intervals) : max_intervals);
      expect_regular(ticks);
      // The first tick lies within one step below the data (no wasted interval).
      if (range.min < range.max) {
        EXPECT_GT(ticks.values.front(), range.min - ticks.step * (1 + kTickTolerance_steps));
        EXPECT_LT(ticks.values.back(), range.max + ticks.step * (1 + kTickTolerance_steps));
      }
    }
  }
}

TEST(PlotTicks, CoveringTicksUseTheSmallestStepThatFits) {
  // 0.6..1.8 in 6 intervals: step 0.2 exactly (0.6 / 0.2 rounds below 3 in binary).
  const Ticks ticks = covering_ticks(0.6, 1.8, 6);
  EXPECT_DOUBLE_EQ(ticks.step, 0.2);
  EXPECT_EQ(ticks.values.size(), 7u);
  EXPECT_DOUBLE_EQ(ticks.values.front(), 0.6);
  EXPECT_DOUBLE_EQ(ticks.values.back(), 1.8);
  // -164..141 in 6 intervals: step 50 needs 7 (-200..150), so the step is 100.
  EXPECT_DOUBLE_EQ(covering_ticks(-164, 141, 6).step, 100);
  EXPECT_DOUBLE_EQ(covering_ticks(-164, 141, 7).step, 50);
}

TEST(PlotTicks, TicksWithinStayInsideTheFixedRange) {
  for (const Range& range : kRanges) {
    if (!(range.min < range.max)) continue;
    for (int max_intervals = 1; max_intervals <= 12; ++max_intervals) {
      const Ticks ticks = ticks_within(range.min, range.max, max_intervals);
      EXPECT_TRUE(is_one_two_five(ticks));
      EXPECT_EQ(ticks.min, range.min);
      EXPECT_EQ(ticks.max, range.max);
      EXPECT_GE(ticks.step * max_intervals, (range.max - range.min) * (1 - kTickTolerance_steps));
      for (const double value : ticks.values) {
        EXPECT_GE(value, range.min - kTickTolerance_steps * ticks.step);
        EXPECT_LE(value, range.max + kTickTolerance_steps * ticks.step);
      }
      expect_regular(ticks);
    }
  }
}

TEST(PlotTicks, BadTickInputThrows) {
  EXPECT_THROW((void)covering_ticks(kNaN, 1, 5), std::invalid_argument);
  EXPECT_THROW((void)covering_ticks(0, 1, 0), std::invalid_argument);
  EXPECT_THROW((void)ticks_within(1, 1, 5), std::invalid_argument);
  EXPECT_THROW((void)ticks_within(0, kInf, 5), std::invalid_argument);
}

TEST(PlotTicks, LabelsHaveTheDecimalsOfTheStep) {
  const Ticks tenths = covering_ticks(-0.2, 0.8, 5);  // step 0.2
  EXPECT_EQ(format_tick(0.4, tenths), "0.4");
  EXPECT_EQ(format_tick(-0.2, tenths), "-0.2");
  EXPECT_EQ(format_tick(0.0, tenths), "0.0");
  EXPECT_EQ(format_tick(-1e-17, tenths), "0.0");  // rounding noise never shows as "-0.0"
  const Ticks hundreds = covering_ticks(-164, 141, 6);
  EXPECT_EQ(format_tick(-200, hundreds), "-200");
  const Ticks millions = covering_ticks(0, 2.5e6, 5);  // step 5e5: scientific
  EXPECT_EQ(format_tick(1.5e6, millions), "1.5e+06");
  EXPECT_EQ(format_tick(0, millions), "0");
  const Ticks tiny = covering_ticks(0, 6e-5, 3);  // step 2e-5: scientific
  EXPECT_EQ(format_tick(2e-5, tiny), "2e-05");
}

// --- Colours and font ------------------------------------------------------------------------

TEST(PlotColor, DivergingScaleRunsBlueWhiteRed) {
  const Color low = diverging_color(-1, 1), mid = diverging_color(0, 1),
              high = diverging_color(1, 1);
  EXPECT_GT(low.b, low.r);
  EXPECT_GT(high.r, high.b);
  EXPECT_GT(mid.r, 240);
  EXPECT_GT(mid.g, 240);
  EXPECT_GT(mid.b, 240);
  // Symmetric in magnitude, saturating beyond the limit, grey for NaN.
  EXPECT_EQ(diverging_color(-7, 2), diverging_color(-2, 2));
  EXPECT_EQ(diverging_color(7, 2), high);
  const Color empty = diverging_color(kNaN, 1);
  EXPECT_EQ(empty.r, empty.g);
  EXPECT_EQ(empty.g, empty.b);
  EXPECT_NE(palette_color(0), palette_color(1));
  EXPECT_EQ(palette_color(0), palette_color(8));
}

TEST(PlotFont, EveryPrintableCharacterHasInkExceptSpace) {
  for (char c = font::kFirstChar; c <= font::kLastChar; ++c) {
    int ink = 0;
    for (int row = 0; row < font::kGlyphHeight_px; ++row) {
      for (int column = 0; column < font::kGlyphWidth_px; ++column) {
        ink += font::ink(font::glyph(c), column, row) ? 1 : 0;
      }
    }
    if (c == ' ') {
      EXPECT_EQ(ink, 0);
    } else {
      EXPECT_GT(ink, 0) << "glyph '" << c << "' is blank";
    }
  }
  // Characters outside the table draw as '?'.
  EXPECT_EQ(font::glyph('\t'), font::glyph('?'));
}

}  // namespace
}  // namespace roverlab::plot
