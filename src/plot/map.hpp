#pragma once
/// Maps of 2-D sections: scalar fields with a colour bar (e.g. von Mises stress in MPa) and category
/// maps with a legend (e.g. tissue maps in the paper's colours), each with a scale bar in mm.
#include <cstdint>
#include <string>
#include <vector>

#include "plot/colour.hpp"
#include "plot/format.hpp"

namespace fgs::plot {

/// Title and geometry of a map.
struct MapSpec {
  std::string title;
  int pixels_per_cell = 2;  ///< pixels (PDF: points) per cell edge, at least 1
  double cell_mm = 0;       ///< edge of one cell [mm]; > 0 draws a scale bar in mm under the map
  std::string note;         ///< optional line under the map (orientation, plane)
};

/// A w x h scalar field drawn with colormap() over [vmin, vmax] (values clamped; NaN dark grey) and
/// a colour bar labelled `bar_label` (name and unit, e.g. "von Mises [MPa]"). `values` has w*h
/// entries, row-major, row 0 at the top. `mask` (optional, w*h entries): 0 = background, drawn light
/// grey. If vmax <= vmin the range [vmin, vmin + 1] is used. Throws std::invalid_argument on sizes.
std::string scalar_map(const std::vector<float>& values, int w, int h, double vmin, double vmax,
                       const std::string& bar_label, const MapSpec& spec, Format format,
                       const std::vector<std::uint8_t>* mask = nullptr);

/// A w x h map of category codes (row-major, row 0 at the top) coloured by palette[code] (codes past
/// the palette magenta) with a legend of swatches and `legend_names` (entry i names code i; empty
/// names are left out). Throws std::invalid_argument on sizes.
std::string category_map(const std::vector<std::uint8_t>& codes, int w, int h,
                         const std::vector<Rgb>& palette, const std::vector<std::string>& legend_names,
                         const MapSpec& spec, Format format);

/// Length [mm] of a map's scale bar: 1, 2 or 5 times a power of ten, about a fifth of `width_mm`.
double scale_bar_mm(double width_mm);

}  // namespace fgs::plot
