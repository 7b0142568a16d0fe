#include "plot/map.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

#include "plot/canvas.hpp"
#include "plot/line_plot.hpp"

namespace fgs::plot {

namespace {

constexpr Rgb kBlack{0, 0, 0};
constexpr Rgb kBackground{215, 215, 215};
constexpr Rgb kNan{70, 70, 70};
constexpr double kMargin = 12, kFont = 12, kTitleFont = 15;

/// Paint a w x h cell map at (x0, y0), ppc pixels per cell, colours from `colour_of(cell index)`.
void paint_cells(const Canvas& c, int w, int h, int ppc, double x0, double y0,
                 const std::function<Rgb(std::size_t)>& colour_of) {
  const int mw = w * ppc, mh = h * ppc;
  cairo_surface_t* img = cairo_image_surface_create(CAIRO_FORMAT_RGB24, mw, mh);
  cairo_surface_flush(img);
  unsigned char* data = cairo_image_surface_get_data(img);
  const int stride = cairo_image_surface_get_stride(img);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const Rgb col = colour_of(std::size_t(j) * std::size_t(w) + std::size_t(i));
      const std::uint32_t p = (std::uint32_t(col.r) << 16) | (std::uint32_t(col.g) << 8) | col.b;
      for (int dy = 0; dy < ppc; ++dy) {
        auto* row = reinterpret_cast<std::uint32_t*>(data + std::size_t(j * ppc + dy) * stride);
        for (int dx = 0; dx < ppc; ++dx) row[i * ppc + dx] = p;
      }
    }
  cairo_surface_mark_dirty(img);
  cairo_t* cr = c.cr();
  cairo_save(cr);
  cairo_set_source_surface(cr, img, x0, y0);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
  cairo_rectangle(cr, x0, y0, mw, mh);
  cairo_fill(cr);
  cairo_restore(cr);
  cairo_surface_destroy(img);
  cairo_rectangle(cr, x0 - 0.5, y0 - 0.5, mw + 1, mh + 1);
  c.set_colour({90, 90, 90});
  cairo_set_line_width(cr, 1.0);
  cairo_stroke(cr);
}

/// Height under the map taken by the scale bar and the note.
double below_map(const MapSpec& spec) { return (spec.cell_mm > 0 ? 24 : 0) + (spec.note.empty() ? 0 : 20); }

/// Scale bar and note under a map whose bottom-left corner is (x0, y) and width `mw` pixels.
void draw_below(Canvas& c, const MapSpec& spec, double x0, double y, double mw, int ppc) {
  cairo_t* cr = c.cr();
  if (spec.cell_mm > 0) {
    const double px_per_mm = ppc / spec.cell_mm;
    const double len = scale_bar_mm(mw / px_per_mm);
    const double bw = len * px_per_mm, by = y + 12;
    cairo_rectangle(cr, x0, by, bw, 4);
    c.set_colour(kBlack);
    cairo_fill(cr);
    cairo_set_line_width(cr, 1.0);
    cairo_move_to(cr, x0 + 0.5, by - 3);
    cairo_line_to(cr, x0 + 0.5, by + 7);
    cairo_move_to(cr, x0 + bw - 0.5, by - 3);
    cairo_line_to(cr, x0 + bw - 0.5, by + 7);
    cairo_stroke(cr);
    c.text(x0 + bw + 6, by + 2, tick_label(len, len) + " mm", kFont, HAlign::kLeft, VAlign::kMiddle);
    y += 24;
  }
  if (!spec.note.empty()) c.text(x0, y + 4, spec.note, kFont, HAlign::kLeft, VAlign::kTop, {60, 60, 60});
}

double title_height(const MapSpec& spec) { return spec.title.empty() ? kMargin : 40; }

}  // namespace

double scale_bar_mm(double width_mm) {
  if (!(width_mm > 0) || !std::isfinite(width_mm)) return 1.0;
  const double raw = width_mm / 5.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * mag;
}

std::string scalar_map(const std::vector<float>& values, int w, int h, double vmin, double vmax,
                       const std::string& bar_label, const MapSpec& spec, Format format,
                       const std::vector<std::uint8_t>* mask) {
  if (w <= 0 || h <= 0 || values.size() != std::size_t(w) * std::size_t(h))
    throw std::invalid_argument("scalar_map: values must have w*h entries");
  if (mask && mask->size() != values.size())
    throw std::invalid_argument("scalar_map: mask must have w*h entries");
  if (!(vmax > vmin)) vmax = vmin + 1.0;
  const int ppc = std::max(spec.pixels_per_cell, 1);
  const double mw = double(w) * ppc, mh = double(h) * ppc;
  const double top = title_height(spec);
  const double bar_w = 18, bar_h = std::max(mh, 160.0);
  const std::vector<double> ticks = nice_ticks(vmin, vmax, 6);
  const double step = ticks.size() >= 2 ? ticks[1] - ticks[0] : vmax - vmin;
  Canvas measure(Format::kPng, 1, 1, "");
  double label_w = 0;
  for (double t : ticks) label_w = std::max(label_w, measure.text_width(tick_label(t, step), kFont));
  const double bar_x = kMargin + mw + 24;
  const double width = std::max({bar_x + bar_w + 6 + label_w + 8 + kFont + 4 + kMargin,
                                 2 * kMargin + measure.text_width(spec.title, kTitleFont, true),
                                 2 * kMargin + measure.text_width(spec.note, kFont)});
  const double height = top + std::max(mh + below_map(spec), bar_h) + kMargin;
  Canvas c(format, int(std::ceil(width)), int(std::ceil(height)), spec.title);
  cairo_t* cr = c.cr();
  if (!spec.title.empty()) c.text(kMargin, 12, spec.title, kTitleFont, HAlign::kLeft, VAlign::kTop, kBlack, true);
  paint_cells(c, w, h, ppc, kMargin, top, [&](std::size_t k) {
    if (mask && (*mask)[k] == 0) return kBackground;
    if (std::isnan(values[k])) return kNan;
    return colormap((values[k] - vmin) / (vmax - vmin));
  });
  draw_below(c, spec, kMargin, top + mh, mw, ppc);
  // Colour bar, vmax at the top, drawn as a gradient so that vector output stays smooth.
  cairo_pattern_t* grad = cairo_pattern_create_linear(0, top + bar_h, 0, top);
  for (int i = 0; i <= 20; ++i) {
    const Rgb col = colormap(i / 20.0);
    cairo_pattern_add_color_stop_rgb(grad, i / 20.0, col.r / 255.0, col.g / 255.0, col.b / 255.0);
  }
  cairo_rectangle(cr, bar_x, top, bar_w, bar_h);
  cairo_set_source(cr, grad);
  cairo_fill(cr);
  cairo_pattern_destroy(grad);
  cairo_rectangle(cr, bar_x - 0.5, top - 0.5, bar_w + 1, bar_h + 1);
  c.set_colour(kBlack);
  cairo_set_line_width(cr, 1.0);
  cairo_stroke(cr);
  for (double t : ticks) {
    const double y = std::floor(top + (vmax - t) / (vmax - vmin) * bar_h) + 0.5;
    cairo_move_to(cr, bar_x + bar_w, y);
    cairo_line_to(cr, bar_x + bar_w + 4, y);
    cairo_stroke(cr);
    c.text(bar_x + bar_w + 6, y, tick_label(t, step), kFont, HAlign::kLeft, VAlign::kMiddle);
  }
  c.text(bar_x + bar_w + 6 + label_w + 8, top + 0.5 * bar_h, bar_label, kFont, HAlign::kCentre, VAlign::kTop,
         kBlack, false, true);
  return c.finish();
}

std::string category_map(const std::vector<std::uint8_t>& codes, int w, int h,
                         const std::vector<Rgb>& palette, const std::vector<std::string>& legend_names,
                         const MapSpec& spec, Format format) {
  if (w <= 0 || h <= 0 || codes.size() != std::size_t(w) * std::size_t(h))
    throw std::invalid_argument("category_map: codes must have w*h entries");
  const int ppc = std::max(spec.pixels_per_cell, 1);
  const double mw = double(w) * ppc, mh = double(h) * ppc;
  const double top = title_height(spec), row = 20;
  Canvas measure(Format::kPng, 1, 1, "");
  double names_w = 0;
  int entries = 0;
  for (std::size_t i = 0; i < legend_names.size() && i < palette.size(); ++i)
    if (!legend_names[i].empty()) {
      names_w = std::max(names_w, measure.text_width(legend_names[i], kFont));
      ++entries;
    }
  const double leg_x = kMargin + mw + 20;
  const double width = std::max({leg_x + (entries ? 20 + names_w : 0) + kMargin,
                                 2 * kMargin + measure.text_width(spec.title, kTitleFont, true),
                                 2 * kMargin + measure.text_width(spec.note, kFont)});
  const double height = top + std::max(mh + below_map(spec), entries * row) + kMargin;
  Canvas c(format, int(std::ceil(width)), int(std::ceil(height)), spec.title);
  cairo_t* cr = c.cr();
  if (!spec.title.empty()) c.text(kMargin, 12, spec.title, kTitleFont, HAlign::kLeft, VAlign::kTop, kBlack, true);
  paint_cells(c, w, h, ppc, kMargin, top, [&](std::size_t k) {
    return codes[k] < palette.size() ? palette[codes[k]] : Rgb{255, 0, 255};
  });
  draw_below(c, spec, kMargin, top + mh, mw, ppc);
  int k = 0;
  for (std::size_t i = 0; i < legend_names.size() && i < palette.size(); ++i) {
    if (legend_names[i].empty()) continue;
    const double y = top + k * row;
    cairo_rectangle(cr, leg_x + 0.5, y + 0.5, 13, 13);
    c.set_colour(palette[i]);
    cairo_fill_preserve(cr);
    c.set_colour({110, 110, 110});
    cairo_set_line_width(cr, 1.0);
    cairo_stroke(cr);
    c.text(leg_x + 20, y + 7, legend_names[i], kFont, HAlign::kLeft, VAlign::kMiddle);
    ++k;
  }
  return c.finish();
}

}  // namespace fgs::plot
