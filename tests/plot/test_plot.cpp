// The plot module: ticks, line plots and maps rendered through Cairo to PNG (decoded and inspected),
// SVG (well-formed, labels as text) and PDF.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "plot/colour.hpp"
#include "plot/format.hpp"
#include "plot/grid.hpp"
#include "plot/line_plot.hpp"
#include "plot/map.hpp"

using namespace fgs::plot;

namespace {

bool near(Rgb a, Rgb b, int tol) {
  return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}

/// Pixels of `r` within `tol` of `c` in the box [x0, x1] x [y0, y1] (whole image by default).
int count_near(const Raster& r, Rgb c, int tol, int x0 = 0, int y0 = 0, int x1 = -1, int y1 = -1) {
  if (x1 < 0) x1 = r.width - 1;
  if (y1 < 0) y1 = r.height - 1;
  int n = 0;
  for (int y = std::max(y0, 0); y <= std::min(y1, r.height - 1); ++y)
    for (int x = std::max(x0, 0); x <= std::min(x1, r.width - 1); ++x) n += near(r.at(x, y), c, tol);
  return n;
}

int count_not_white(const Raster& r) {
  int n = 0;
  for (const Rgb& p : r.pixels) n += !(p == Rgb{255, 255, 255});
  return n;
}

/// True if `xml` is one element with properly nested start and end tags (comments, processing
/// instructions and self-closing tags allowed; attribute values may hold '>').
bool well_formed(const std::string& xml, std::string* why) {
  std::vector<std::string> open;
  std::size_t i = 0, roots = 0;
  while ((i = xml.find('<', i)) != std::string::npos) {
    if (xml.compare(i, 4, "<!--") == 0) {
      i = xml.find("-->", i);
      if (i == std::string::npos) return *why = "unterminated comment", false;
      continue;
    }
    if (xml.compare(i, 2, "<?") == 0) {
      i = xml.find("?>", i);
      if (i == std::string::npos) return *why = "unterminated processing instruction", false;
      continue;
    }
    std::size_t j = i + 1;
    char quote = 0;
    for (; j < xml.size(); ++j) {
      if (quote) {
        if (xml[j] == quote) quote = 0;
      } else if (xml[j] == '"' || xml[j] == '\'') {
        quote = xml[j];
      } else if (xml[j] == '>') {
        break;
      } else if (xml[j] == '<') {
        return *why = "'<' inside a tag at " + std::to_string(j), false;
      }
    }
    if (j >= xml.size()) return *why = "unterminated tag", false;
    const std::string tag = xml.substr(i + 1, j - i - 1);
    const bool closing = tag[0] == '/', self = tag.back() == '/';
    const std::string name = tag.substr(closing ? 1 : 0, tag.find_first_of(" \t\n/>", 1) - (closing ? 1 : 0));
    if (closing) {
      if (open.empty() || open.back() != name) return *why = "unexpected </" + name + ">", false;
      open.pop_back();
    } else if (!self) {
      if (open.empty()) ++roots;
      open.push_back(name);
    } else if (open.empty()) {
      ++roots;
    }
    // Text between tags must not hold a bare '&' that starts no entity.
    i = j + 1;
    const std::size_t next = xml.find('<', i);
    const std::string text = xml.substr(i, next == std::string::npos ? std::string::npos : next - i);
    for (std::size_t a = text.find('&'); a != std::string::npos; a = text.find('&', a + 1))
      if (text.find(';', a) == std::string::npos) return *why = "bare '&' in text", false;
  }
  if (!open.empty()) return *why = "<" + open.back() + "> never closed", false;
  if (roots != 1) return *why = std::to_string(roots) + " root elements", false;
  return true;
}

bool is_nice(double step) {
  const double m = step / std::pow(10.0, std::floor(std::log10(step) + 1e-12));
  return std::abs(m - 1) < 1e-6 || std::abs(m - 2) < 1e-6 || std::abs(m - 5) < 1e-6 ||
         std::abs(m - 10) < 1e-6;
}

const Rgb kBlue{10, 20, 230};

std::vector<Series> ingrowth_series() {
  return {Series{"ingrowth", {0, 50, 100, 150}, {0, 20, 40, 60}, kBlue}};
}
PlotSpec ingrowth_spec() { return PlotSpec{"Bone ingrowth", "day", "% of pore volume", 600, 400, 0.0, 150.0, 0.0, 80.0}; }

}  // namespace

TEST(NiceTicks, StepsAreOneTwoFiveTimesPowersOfTenInsideTheRange) {
  for (double lo : {-1234.5, -3.0, 0.0, 0.001, 7.25, 1e5}) {
    for (double span : {1e-3, 0.37, 1.0, 9.9, 150.0, 2.5e4}) {
      const double hi = lo + span;
      const auto t = nice_ticks(lo, hi, 6);
      ASSERT_GE(t.size(), 2u) << lo << " " << hi;
      EXPECT_LE(t.size(), 13u);
      const double step = t[1] - t[0];
      EXPECT_TRUE(is_nice(step)) << step;
      for (double v : t) {
        EXPECT_GE(v, lo - 1e-9 * span);
        EXPECT_LE(v, hi + 1e-9 * span);
      }
      EXPECT_LT(t.front() - step, lo);
      EXPECT_GT(t.back() + step, hi);
    }
  }
}

TEST(NiceTicks, LabelsUseTheDecimalsTheStepNeeds) {
  EXPECT_EQ(tick_label(20.0, 10.0), "20");
  EXPECT_EQ(tick_label(0.5, 0.1), "0.5");
  EXPECT_EQ(tick_label(0.25, 0.25), "0.25");
  EXPECT_EQ(tick_label(2.5, 2.5), "2.5");
  EXPECT_EQ(tick_label(-1e-17, 0.2), "0.0");
  EXPECT_EQ(tick_label(3e7, 1e7), "3e+07");
}

TEST(LinePlot, PngHasTheSizeAxesAndCurveInsideTheFrame) {
  const auto series = ingrowth_series();
  const PlotSpec spec = ingrowth_spec();
  const std::string png = line_plot_png(series, spec);
  ASSERT_EQ(png.substr(1, 3), "PNG");
  const Raster r = read_png(png);
  EXPECT_EQ(r.width, 600);
  EXPECT_EQ(r.height, 400);
  EXPECT_GT(count_not_white(r), 2000);  // frame, ticks, labels, curve
  const Frame f = line_plot_frame(series, spec);
  EXPECT_GT(f.left, 30);
  EXPECT_LT(f.right, 600);
  EXPECT_DOUBLE_EQ(f.x_hi, 150.0);
  EXPECT_DOUBLE_EQ(f.y_hi, 80.0);
  // The curve passes through its mapped points and stays inside the frame.
  for (std::size_t i = 1; i + 1 < series[0].x.size(); ++i) {
    const int x = int(f.px(series[0].x[i])), y = int(f.py(series[0].y[i]));
    EXPECT_GT(count_near(r, kBlue, 60, x - 2, y - 2, x + 2, y + 2), 0) << i;
  }
  EXPECT_GT(count_near(r, kBlue, 40), 300);
  EXPECT_EQ(count_near(r, kBlue, 100, 0, 0, int(f.left) - 2, r.height - 1), 0);
  EXPECT_EQ(count_near(r, kBlue, 100, 0, int(f.bottom) + 2, r.width - 1, r.height - 1), 0);
  // Tick labels and axis labels put dark pixels left of and below the frame.
  EXPECT_GT(count_near(r, {0, 0, 0}, 90, 0, int(f.top), int(f.left) - 8, int(f.bottom)), 100);
  EXPECT_GT(count_near(r, {0, 0, 0}, 90, int(f.left), int(f.bottom) + 8, int(f.right), r.height - 1), 100);
  // A series outside the fixed range is clipped away entirely (no label, so no legend).
  const Raster clipped = read_png(line_plot_png({Series{"", {0, 150}, {500, 600}, kBlue}}, spec));
  EXPECT_EQ(count_near(clipped, kBlue, 100), 0);
}

TEST(LinePlot, LegendAndMarkersAndBadInput) {
  const Rgb red{220, 30, 30}, green{20, 160, 40};
  Series a{"paper", {1, 2, 3}, {5, 7, 6}, red, true, false, Marker::kSquare};
  Series b{"model", {1, 2, 3}, {1, 2, std::nan("")}, green};
  PlotSpec spec{"t", "x [mm]", "y [MPa]"};
  const Raster r = read_png(line_plot_png({a, b}, spec));
  EXPECT_EQ(r.width, 900);
  EXPECT_EQ(r.height, 560);
  // Three data squares (about 5.4 px wide) and one in the legend.
  const int reds = count_near(r, red, 30);
  EXPECT_GT(reds, 4 * 16);
  EXPECT_LT(reds, 4 * 49);
  EXPECT_GT(count_near(r, green, 30), 50);
  // One point and no data still give valid plots.
  EXPECT_EQ(read_png(line_plot_png({Series{"p", {2}, {2}, red, true, false}}, PlotSpec{})).width, 900);
  EXPECT_EQ(read_png(line_plot_png({}, PlotSpec{})).height, 560);
  EXPECT_THROW(line_plot_png({Series{"bad", {1, 2}, {1}, red}}, PlotSpec{}), std::invalid_argument);
}

TEST(LinePlot, SvgIsWellFormedWithTheLabelsAsText) {
  Series s{"mean < sd & more", {0, 1, 2}, {0, 1, 4}, {1, 2, 3}};
  const std::string svg = line_plot_svg({s}, PlotSpec{"Title", "day", "stress [MPa]", 640, 480});
  std::string why;
  EXPECT_TRUE(well_formed(svg, &why)) << why;
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("width=\"640px\""), std::string::npos) << svg.substr(0, 300);
  EXPECT_NE(svg.find("<title>Title</title>"), std::string::npos);
  EXPECT_NE(svg.find(">day</text>"), std::string::npos);
  EXPECT_NE(svg.find(">stress [MPa]</text>"), std::string::npos);
  EXPECT_NE(svg.find(">mean &lt; sd &amp; more</text>"), std::string::npos);
  EXPECT_NE(svg.find("rgb(0.392157%,0.784314%,1.176471%)"), std::string::npos);  // the series colour
  // Same plot, same bytes.
  EXPECT_EQ(svg, line_plot_svg({s}, PlotSpec{"Title", "day", "stress [MPa]", 640, 480}));
  EXPECT_EQ(line_plot_png({s}, PlotSpec{}), line_plot_png({s}, PlotSpec{}));
}

TEST(LinePlot, PdfIsAPdfDocument) {
  const std::string pdf = line_plot_pdf(ingrowth_series(), ingrowth_spec());
  EXPECT_EQ(pdf.rfind("%PDF-", 0), 0u);
  EXPECT_NE(pdf.find("%%EOF", pdf.size() - 8), std::string::npos);
  EXPECT_GT(pdf.size(), 2000u);
}

TEST(ScalarMap, CellsUseTheColourMapMaskIsGreyAndTheBarHasBothEnds) {
  const int w = 5, h = 3, ppc = 6;
  std::vector<float> v(w * h);
  for (int i = 0; i < w * h; ++i) v[i] = float(i);
  v[7] = std::nanf("");
  std::vector<std::uint8_t> mask(w * h, 1);
  mask[2] = 0;
  MapSpec spec{"von Mises", ppc, 0.5, "+x right"};
  const Raster r = read_png(scalar_map(v, w, h, 0.0, 14.0, "von Mises [MPa]", spec, Format::kPng, &mask));
  // Map origin: margin 12, top 40 (with a title); cell centres are exact colours.
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const int k = j * w + i;
      const Rgb expect = k == 2 ? Rgb{215, 215, 215} : k == 7 ? Rgb{70, 70, 70} : colormap(v[k] / 14.0);
      EXPECT_EQ(r.at(12 + i * ppc + ppc / 2, 40 + j * ppc + ppc / 2), expect) << i << "," << j;
    }
  EXPECT_GT(count_near(r, colormap(1.0), 6), 20);
  EXPECT_GT(count_near(r, colormap(0.0), 6), 20);
  // Scale bar under the map: 0.5 mm cells, 2.5 mm wide map -> a 0.5 mm bar of 6 px, 4 px thick.
  EXPECT_DOUBLE_EQ(scale_bar_mm(2.5), 0.5);
  EXPECT_GE(count_near(r, {0, 0, 0}, 10, 12, 40 + h * ppc + 12, 12 + 5, 40 + h * ppc + 15), 6 * 4 - 4);
  const std::string svg = scalar_map(v, w, h, 0.0, 14.0, "von Mises [MPa]", spec, Format::kSvg, &mask);
  std::string why;
  EXPECT_TRUE(well_formed(svg, &why)) << why;
  EXPECT_NE(svg.find(">von Mises [MPa]</text>"), std::string::npos);
  EXPECT_NE(svg.find(">0.5 mm</text>"), std::string::npos);
  EXPECT_THROW(scalar_map(v, 4, 3, 0, 1, "", MapSpec{}, Format::kPng), std::invalid_argument);
}

TEST(CategoryMap, PaletteColoursLegendAndScaleBar) {
  const std::vector<Rgb> pal{{255, 255, 255}, {0, 0, 0}, {200, 60, 160}, {0, 170, 0}};
  const std::vector<std::uint8_t> codes{0, 1, 2, 3, 3, 9};
  MapSpec spec{"tissue", 4, 0.1, ""};
  const std::string png =
      category_map(codes, 3, 2, pal, {"empty", "scaffold", "", "MSC"}, spec, Format::kPng);
  const Raster r = read_png(png);
  EXPECT_EQ(r.at(12 + 4 * 1 + 1, 41), (Rgb{0, 0, 0}));
  EXPECT_EQ(r.at(12 + 4 * 2 + 2, 41), (Rgb{200, 60, 160}));
  EXPECT_EQ(r.at(12 + 4 * 2 + 2, 40 + 4 + 2), (Rgb{255, 0, 255}));  // code past the palette
  // MSC green: two cells (16 px each) and one legend swatch (12 x 12 inside its outline).
  const int green = count_near(r, {0, 170, 0}, 4);
  EXPECT_GE(green, 2 * 16 + 100);
  EXPECT_LE(green, 2 * 16 + 14 * 14);
  // Code 2 has no legend entry (empty name): only its cell.
  EXPECT_EQ(count_near(r, {200, 60, 160}, 4), 16);
  const std::string svg = category_map(codes, 3, 2, pal, {"empty", "scaffold", "", "MSC"}, spec, Format::kSvg);
  std::string why;
  EXPECT_TRUE(well_formed(svg, &why)) << why;
  EXPECT_NE(svg.find(">MSC</text>"), std::string::npos);
  EXPECT_NE(svg.find(" mm</text>"), std::string::npos);
  EXPECT_EQ(category_map(codes, 3, 2, pal, {}, spec, Format::kPdf).rfind("%PDF-", 0), 0u);
}

TEST(Png, ReaderRejectsWhatIsNotAPng) {
  EXPECT_THROW(read_png("not a png"), std::runtime_error);
  EXPECT_THROW(read_png(""), std::runtime_error);
  const std::string png = line_plot_png(ingrowth_series(), ingrowth_spec());
  EXPECT_THROW(read_png(png.substr(0, png.size() / 2)), std::runtime_error);
}

TEST(Colormap, EndpointsClampingAndMonotoneLightness) {
  EXPECT_EQ(colormap(-3.0), colormap(0.0));
  EXPECT_EQ(colormap(7.0), colormap(1.0));
  EXPECT_EQ(colormap(std::nan("")), (Rgb{128, 128, 128}));
  auto lightness = [](Rgb c) { return 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b; };
  for (int i = 1; i <= 200; ++i) EXPECT_GE(lightness(colormap(i / 200.0)), lightness(colormap((i - 1) / 200.0)) - 0.5);
  EXPECT_GT(lightness(colormap(1.0)) - lightness(colormap(0.0)), 150.0);
  EXPECT_EQ(hex(Rgb{1, 2, 255}), "#0102ff");
}

TEST(Plot, ImageGridPlacesEachFigureInItsCellScaledToTheCellWidth) {
  // Two solid figures of different sizes and colours: red 40 x 20, blue 80 x 80.
  const std::vector<Rgb> pal{{255, 0, 0}, {0, 0, 255}};
  MapSpec spec;
  spec.pixels_per_cell = 1;
  spec.title = "";
  const std::string red = category_map(std::vector<std::uint8_t>(40 * 20, 0), 40, 20, pal, {}, spec, Format::kPng);
  const std::string blue = category_map(std::vector<std::uint8_t>(80 * 80, 1), 80, 80, pal, {}, spec, Format::kPng);
  const std::string grid = image_grid({{red, blue}, {"", red}}, {"row a", "row b"}, {"day 1", "day 2"}, "t", 100);
  const Raster r = read_png(grid);
  const Raster rb = read_png(blue), rr = read_png(red);
  // Columns: left margin 36, cells 100 wide with 8 px gaps; rows as tall as the tallest scaled figure.
  EXPECT_EQ(r.width, 36 + 2 * (100 + 8) + 8);
  const double row_h = std::max(100.0 * rb.height / rb.width, 100.0 * rr.height / rr.width);
  EXPECT_EQ(r.height, int(64 + 2 * (row_h + 8) + 8));
  // Somewhere in the top-right cell the blue map shows, in the bottom-left (blank) cell nothing does.
  auto count = [&](int x0, int y0, int w, int h, Rgb c) {
    int n = 0;
    for (int y = y0; y < y0 + h; ++y)
      for (int x = x0; x < x0 + w; ++x) n += r.at(x, y).r == c.r && r.at(x, y).g == c.g && r.at(x, y).b == c.b;
    return n;
  };
  EXPECT_GT(count(36 + 108, 64, 100, int(row_h), {0, 0, 255}), 100);
  EXPECT_EQ(count(36, int(64 + row_h + 8), 100, int(row_h), {0, 0, 255}), 0);
  EXPECT_EQ(count(36, int(64 + row_h + 8), 100, int(row_h), {255, 0, 0}), 0);
  EXPECT_THROW(image_grid({{red}}, {"a", "b"}, {"d"}, "t"), std::invalid_argument);
  EXPECT_THROW(image_grid({{"not a png"}}, {"a"}, {"d"}, "t"), std::runtime_error);
}
