#pragma once
/// Line plots (PNG raster and SVG), scalar field maps with a colour bar, and category maps with a
/// legend, drawn with io::Image.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "io/image.hpp"

namespace fgs::io {

/// One curve of a line plot: points (x[i], y[i]); x and y have equal length; NaN breaks the line.
struct Series {
  std::string label;  ///< legend text; empty = not in the legend
  std::vector<double> x, y;
  Rgb colour{31, 119, 180};
  bool markers = false;  ///< draw a small square at each point
  bool line = true;      ///< join the points
};

/// Axes, size and optional fixed ranges of a line plot; missing bounds come from the data, widened
/// to "nice" tick values.
struct PlotSpec {
  std::string title, x_label, y_label;
  int width = 900, height = 560;  ///< [pixels], at least 200 x 150
  std::optional<double> x_min, x_max, y_min, y_max;
};

/// Ticks of an axis: values from `lo` to `hi` in steps of 1, 2 or 5 times a power of ten, about
/// `target` of them. Returns at least two values when lo < hi.
std::vector<double> nice_ticks(double lo, double hi, int target = 6);
/// A tick label: fixed point with the decimals the step needs, or exponent form for extreme values.
std::string tick_label(double value, double step);

/// Raster line plot with axes, ticks, tick labels, axis labels, title and legend (placed in the corner
/// of the plot area that covers the fewest data points).
Image line_plot(const std::vector<Series>& series, const PlotSpec& spec);
/// The same plot as an SVG document (same layout and ranges as line_plot).
std::string line_plot_svg(const std::vector<Series>& series, const PlotSpec& spec);

/// A w x h scalar field drawn with colormap() over [vmin, vmax] (values clamped; NaN drawn dark grey),
/// `pixels_per_cell` pixels per cell, a title above and a labelled colour bar in `unit` to the right.
/// `values` has w*h entries, row-major, row 0 at the top. `mask` (optional, w*h entries): 0 =
/// background, drawn light grey. If vmax <= vmin the range [vmin, vmin + 1] is used.
Image scalar_map(const std::vector<float>& values, int w, int h, double vmin, double vmax,
                 const std::string& title, const std::string& unit, int pixels_per_cell = 2,
                 const std::vector<std::uint8_t>* mask = nullptr);

/// A w x h map of category codes (row-major, row 0 at the top) coloured by palette[code] (codes past
/// the palette drawn magenta), with a title and a legend of palette swatches and `legend_names`
/// (entry i names code i; empty names are left out of the legend).
Image category_map(const std::vector<std::uint8_t>& codes, int w, int h, const std::vector<Rgb>& palette,
                   const std::vector<std::string>& legend_names, const std::string& title,
                   int pixels_per_cell = 2);

}  // namespace fgs::io
