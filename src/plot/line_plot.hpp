#pragma once
/// Line and scatter plots with axes, ticks, tick labels, axis labels (with units), a title and a
/// legend, rendered with Cairo to PNG, SVG or PDF.
#include <optional>
#include <string>
#include <vector>

#include "plot/colour.hpp"
#include "plot/format.hpp"

namespace fgs::plot {

/// Point symbols of a series drawn with markers.
enum class Marker { kCircle, kSquare, kDiamond, kTriangle };

/// One curve of a plot: points (x[i], y[i]); x and y have equal length; NaN breaks the line.
struct Series {
  std::string label;  ///< legend text; empty = not in the legend
  std::vector<double> x, y;
  Rgb colour{31, 119, 180};
  bool markers = false;  ///< draw a symbol at each point
  bool line = true;      ///< join the points
  Marker marker = Marker::kCircle;
  bool dashed = false;   ///< dashed line
};

/// Axes, size and optional fixed ranges of a plot; missing bounds come from the data with a margin
/// of 4 % of its span. Put the unit in the axis label, e.g. "z [mm]".
struct PlotSpec {
  std::string title, x_label, y_label;
  int width = 900, height = 560;  ///< [pixels] (PDF: points), at least 200 x 150
  std::optional<double> x_min{}, x_max{}, y_min{}, y_max{};
};

/// Where a plot put its data: the plot area [pixels from the top-left corner] and the axis ranges.
struct Frame {
  double left = 0, top = 0, right = 1, bottom = 1;
  double x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;
  double px(double x) const { return left + (x - x_lo) / (x_hi - x_lo) * (right - left); }
  double py(double y) const { return bottom - (y - y_lo) / (y_hi - y_lo) * (bottom - top); }
};

/// Ticks of an axis: values from `lo` to `hi` in steps of 1, 2 or 5 times a power of ten, about
/// `target` of them. Returns at least two values when lo < hi.
std::vector<double> nice_ticks(double lo, double hi, int target = 6);
/// A tick label: fixed point with the decimals the step needs, or exponent form for extreme values.
std::string tick_label(double value, double step);

/// The plot rendered as `format` file bytes. The legend sits in the corner of the plot area that
/// covers the fewest data points. Throws std::invalid_argument if a series' x and y differ in length.
std::string line_plot(const std::vector<Series>& series, const PlotSpec& spec, Format format);
/// The frame line_plot() uses for these series and spec (for overlays on the figure).
Frame line_plot_frame(const std::vector<Series>& series, const PlotSpec& spec);

inline std::string line_plot_png(const std::vector<Series>& s, const PlotSpec& spec) {
  return line_plot(s, spec, Format::kPng);
}
inline std::string line_plot_svg(const std::vector<Series>& s, const PlotSpec& spec) {
  return line_plot(s, spec, Format::kSvg);
}
inline std::string line_plot_pdf(const std::vector<Series>& s, const PlotSpec& spec) {
  return line_plot(s, spec, Format::kPdf);
}

}  // namespace fgs::plot
