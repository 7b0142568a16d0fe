#include <gtest/gtest.h>

#include <cmath>

#include "io/csv.hpp"
#include "io/font.hpp"
#include "io/plot.hpp"

using fgs::io::Image;
using fgs::io::PlotSpec;
using fgs::io::Rgb;
using fgs::io::Series;

namespace {
int count_colour(const Image& img, Rgb c, int x0 = 0, int y0 = 0, int x1 = -1, int y1 = -1) {
  if (x1 < 0) x1 = img.width() - 1;
  if (y1 < 0) y1 = img.height() - 1;
  int n = 0;
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) n += img.get(x, y) == c;
  return n;
}
bool is_nice(double step) {
  const double m = step / std::pow(10.0, std::floor(std::log10(step) + 1e-12));
  return std::abs(m - 1) < 1e-6 || std::abs(m - 2) < 1e-6 || std::abs(m - 5) < 1e-6 ||
         std::abs(m - 10) < 1e-6;
}
}  // namespace

TEST(NiceTicks, StepsAreOneTwoFiveTimesPowersOfTenInsideTheRange) {
  for (double lo : {-1234.5, -3.0, 0.0, 0.001, 7.25, 1e5}) {
    for (double span : {1e-3, 0.37, 1.0, 9.9, 150.0, 2.5e4}) {
      const double hi = lo + span;
      const auto t = fgs::io::nice_ticks(lo, hi, 6);
      ASSERT_GE(t.size(), 2u) << lo << " " << hi;
      EXPECT_LE(t.size(), 13u);
      const double step = t[1] - t[0];
      EXPECT_TRUE(is_nice(step)) << step;
      // The exact nice step (t[1] - t[0] carries the rounding of large tick values).
      const double mag = std::pow(10.0, std::floor(std::log10(step) + 1e-12));
      const double exact = std::round(step / mag) * mag;
      for (std::size_t i = 0; i < t.size(); ++i) {
        EXPECT_GE(t[i], lo - 1e-9 * span);
        EXPECT_LE(t[i], hi + 1e-9 * span);
        const double k = t[i] / exact;
        EXPECT_NEAR(k, std::round(k), 1e-9 * (std::abs(k) + 1));
        if (i) EXPECT_NEAR(t[i] - t[i - 1], exact, 1e-6 * exact);
      }
      // A further tick would leave the range on either side.
      EXPECT_LT(t.front() - step, lo);
      EXPECT_GT(t.back() + step, hi);
    }
  }
}

TEST(NiceTicks, LabelsUseTheDecimalsTheStepNeeds) {
  EXPECT_EQ(fgs::io::tick_label(20.0, 10.0), "20");
  EXPECT_EQ(fgs::io::tick_label(0.5, 0.1), "0.5");
  EXPECT_EQ(fgs::io::tick_label(0.25, 0.25), "0.25");
  EXPECT_EQ(fgs::io::tick_label(2.5, 2.5), "2.5");
  EXPECT_EQ(fgs::io::tick_label(-1e-17, 0.2), "0.0");
  EXPECT_EQ(fgs::io::tick_label(3e7, 1e7), "3e+07");
}

TEST(LinePlot, CurvePassesThroughMappedPointsAndStaysInsideTheAxes) {
  const Rgb blue{10, 20, 230};
  Series s{"ingrowth", {0, 50, 100, 150}, {0, 20, 40, 60}, blue};
  PlotSpec spec{"Ingrowth", "day", "%", 600, 400, 0.0, 150.0, 0.0, 80.0};
  const Image img = fgs::io::line_plot({s}, spec);
  EXPECT_EQ(img.width(), 600);
  EXPECT_EQ(img.height(), 400);
  const int n = count_colour(img, blue);
  EXPECT_GT(n, 300);
  // Find the plot frame: the first column from the left that is black over most of its height.
  int left = -1;
  for (int x = 0; x < img.width() && left < 0; ++x)
    if (count_colour(img, {0, 0, 0}, x, 0, x, img.height() - 1) > img.height() / 2) left = x;
  ASSERT_GT(left, 0);
  // No curve pixel left of the frame or below the axis.
  EXPECT_EQ(count_colour(img, blue, 0, 0, left - 1, img.height() - 1), 0);
  // A series far outside the fixed range draws nothing (it is clipped), apart from the legend.
  Series out{"", {0, 150}, {500, 600}, blue};
  const Image clipped = fgs::io::line_plot({out}, spec);
  EXPECT_EQ(count_colour(clipped, blue), 0);
}

TEST(LinePlot, LegendMarkersAndAutoRanges) {
  const Rgb red{220, 30, 30}, green{20, 160, 40};
  Series a{"a", {1, 2, 3}, {5, 7, 6}, red, true, false};
  Series b{"b", {1, 2, 3}, {1, 2, std::nan("")}, green};
  PlotSpec spec{"t", "x", "y"};
  spec.x_min = 0.0;
  spec.x_max = 4.0;
  spec.y_min = 0.0;
  spec.y_max = 10.0;
  const Image img = fgs::io::line_plot({a, b}, spec);
  EXPECT_EQ(img.width(), 900);
  // Three markers of 5x5 plus the legend marker (5x5).
  EXPECT_EQ(count_colour(img, red), 4 * 25);
  EXPECT_GT(count_colour(img, green), 50);
  // Degenerate data (one point) still gives a valid plot.
  const Image one = fgs::io::line_plot({Series{"p", {2}, {2}, red, true, false}}, PlotSpec{});
  EXPECT_EQ(count_colour(one, red), 2 * 25);
  EXPECT_THROW(fgs::io::line_plot({Series{"bad", {1, 2}, {1}, red}}, PlotSpec{}), std::invalid_argument);
}

TEST(LinePlot, SvgHasTheSameContent) {
  Series s{"mean < sd & more", {0, 1, 2}, {0, 1, 4}, {1, 2, 3}};
  const std::string svg = fgs::io::line_plot_svg({s}, PlotSpec{"Title", "day", "MPa", 640, 480});
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("width=\"640\" height=\"480\""), std::string::npos);
  EXPECT_NE(svg.find(">Title</text>"), std::string::npos);
  EXPECT_NE(svg.find(">MPa</text>"), std::string::npos);
  EXPECT_NE(svg.find("mean &lt; sd &amp; more"), std::string::npos);
  EXPECT_NE(svg.find("<polyline"), std::string::npos);
  EXPECT_NE(svg.find("stroke=\"#010203\""), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
}

TEST(ScalarMap, CellsUseTheColourMapAndMaskIsGrey) {
  const int w = 5, h = 3, ppc = 3;
  std::vector<float> v(w * h);
  for (int i = 0; i < w * h; ++i) v[i] = float(i);
  std::vector<std::uint8_t> mask(w * h, 1);
  mask[2] = 0;
  const Image img = fgs::io::scalar_map(v, w, h, 0.0, 14.0, "von Mises", "MPa", ppc, &mask);
  // Map origin: margin 10, top 30 (with a title).
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const Rgb expect = (j == 0 && i == 2) ? Rgb{215, 215, 215} : fgs::io::colormap(v[j * w + i] / 14.0);
      for (int s = 0; s < ppc; ++s) EXPECT_EQ(img.get(10 + i * ppc + s, 30 + j * ppc + s), expect);
    }
  // The colour bar holds both ends of the map.
  EXPECT_GT(count_colour(img, fgs::io::colormap(1.0)), 0);
  EXPECT_GT(count_colour(img, fgs::io::colormap(0.0)), 0);
  EXPECT_THROW(fgs::io::scalar_map(v, 4, 3, 0, 1, "", ""), std::invalid_argument);
}

TEST(CategoryMap, PaletteColoursAndLegend) {
  const std::vector<Rgb> pal{{255, 255, 255}, {0, 0, 0}, {80, 80, 80}, {0, 170, 0}};
  std::vector<std::uint8_t> codes{0, 1, 2, 3, 3, 9};
  const Image img = fgs::io::category_map(codes, 3, 2, pal, {"empty", "scaffold", "", "MSC"}, "tissue", 4);
  EXPECT_EQ(img.get(10 + 4 * 1, 30), (Rgb{0, 0, 0}));
  EXPECT_EQ(img.get(10 + 4 * 2 + 3, 30 + 3), (Rgb{80, 80, 80}));
  EXPECT_EQ(img.get(10 + 4 * 2, 30 + 4), (Rgb{255, 0, 255}));  // code past the palette
  // MSC green: two cells (16 px each) and one legend swatch (10x10 interior).
  EXPECT_EQ(count_colour(img, {0, 170, 0}), 2 * 16 + 10 * 10);
  // Grey has no legend entry (empty name): only its cell.
  EXPECT_EQ(count_colour(img, {80, 80, 80}), 16);
}

TEST(Csv, RoundTripsNumbersAndQuotesStrings) {
  fgs::io::CsvWriter w({"day", "ingrowth", "note"});
  const double third = 1.0 / 3.0, tiny = 1.234567890123e-300;
  w.add_row({std::int64_t(3), third, std::string("a, \"b\"")});
  w.add_row({std::int64_t(-4), tiny, std::string("line\nbreak")});
  w.add_row({std::int64_t(5), std::nan(""), std::string("")});
  EXPECT_EQ(w.rows(), 3u);
  EXPECT_THROW(w.add_row({1.0}), std::invalid_argument);
  const auto rows = fgs::io::parse_csv(w.str());
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"day", "ingrowth", "note"}));
  EXPECT_EQ(rows[1][0], "3");
  EXPECT_EQ(std::stod(rows[1][1]), third);
  EXPECT_EQ(rows[1][2], "a, \"b\"");
  EXPECT_EQ(std::stod(rows[2][1]), tiny);
  EXPECT_EQ(rows[2][2], "line\nbreak");
  EXPECT_EQ(rows[3][1], "nan");
  EXPECT_EQ(rows[3][2], "");
  EXPECT_EQ(fgs::io::csv_format(0.1), "0.1");
}
