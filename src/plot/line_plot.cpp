#include "plot/line_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "plot/canvas.hpp"

namespace fgs::plot {

namespace {

constexpr Rgb kBlack{0, 0, 0};
constexpr Rgb kGrid{228, 228, 228};
constexpr Rgb kFrameGrey{120, 120, 120};
constexpr double kTickFont = 12, kLabelFont = 13, kTitleFont = 15, kLegendFont = 12;
constexpr double kTick = 5;  // tick length [pixels]

/// 1, 2 or 5 times a power of ten, close to `raw` (> 0).
double nice_step(double raw) {
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  const double m = f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0;
  return m * mag;
}

/// Range of the data (finite values only); {0, 1} if there is none.
std::pair<double, double> data_range(const std::vector<Series>& series, bool use_x) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Series& s : series)
    for (double v : use_x ? s.x : s.y)
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
  if (!(lo <= hi)) return {0.0, 1.0};
  return {lo, hi};
}

/// Axis range and ticks: fixed bounds are kept, free bounds get a margin.
struct Axis {
  double lo = 0, hi = 1;
  std::vector<double> ticks;
  double step = 0.2;
};

Axis make_axis(std::pair<double, double> data, std::optional<double> fixed_lo,
               std::optional<double> fixed_hi) {
  double lo = fixed_lo.value_or(data.first), hi = fixed_hi.value_or(data.second);
  if (!(hi > lo)) {
    const double pad = lo == 0.0 ? 1.0 : 0.1 * std::abs(lo);
    if (!fixed_lo) lo -= pad;
    if (!fixed_hi || !(hi > lo)) hi = lo + 2 * pad;
  }
  // Free bounds leave a margin of 4 % of the span, so that no marker sits on the frame.
  const double span = hi - lo;
  if (!fixed_lo) lo -= 0.04 * span;
  if (!fixed_hi) hi += 0.04 * span;
  Axis a;
  a.lo = lo;
  a.hi = hi;
  a.ticks = nice_ticks(lo, hi);
  a.step = a.ticks.size() >= 2 ? a.ticks[1] - a.ticks[0] : hi - lo;
  return a;
}

struct Layout {
  int width = 0, height = 0;
  Frame frame;
  Axis x, y;
};

/// Layout of a plot; text is measured on `measure` (any canvas: metrics are unhinted).
Layout make_layout(const std::vector<Series>& series, const PlotSpec& spec, const Canvas& measure) {
  for (const Series& s : series)
    if (s.x.size() != s.y.size())
      throw std::invalid_argument("line_plot: series '" + s.label + "' has x and y of different lengths");
  Layout L;
  L.width = std::max(spec.width, 200);
  L.height = std::max(spec.height, 150);
  L.x = make_axis(data_range(series, true), spec.x_min, spec.x_max);
  L.y = make_axis(data_range(series, false), spec.y_min, spec.y_max);
  double label_w = 0;
  for (double t : L.y.ticks) label_w = std::max(label_w, measure.text_width(tick_label(t, L.y.step), kTickFont));
  Frame& f = L.frame;
  f.left = std::round(12 + (spec.y_label.empty() ? 0 : kLabelFont + 10) + label_w + 6 + kTick);
  f.right = L.width - 22;
  f.top = spec.title.empty() ? 16 : 44;
  f.bottom = L.height - (12 + (spec.x_label.empty() ? 0 : kLabelFont + 8) + kTickFont + 6 + kTick);
  f.x_lo = L.x.lo;
  f.x_hi = L.x.hi;
  f.y_lo = L.y.lo;
  f.y_hi = L.y.hi;
  return L;
}

/// Centre of a 1-pixel line near v, for crisp raster lines.
double snap(double v) { return std::floor(v) + 0.5; }

void marker_path(cairo_t* cr, Marker m, double x, double y, double r) {
  switch (m) {
    case Marker::kCircle:
      cairo_new_sub_path(cr);
      cairo_arc(cr, x, y, r, 0, 2 * M_PI);
      break;
    case Marker::kSquare:
      cairo_rectangle(cr, x - 0.85 * r, y - 0.85 * r, 1.7 * r, 1.7 * r);
      break;
    case Marker::kDiamond:
      cairo_move_to(cr, x, y - 1.25 * r);
      cairo_line_to(cr, x + 1.25 * r, y);
      cairo_line_to(cr, x, y + 1.25 * r);
      cairo_line_to(cr, x - 1.25 * r, y);
      cairo_close_path(cr);
      break;
    case Marker::kTriangle:
      cairo_move_to(cr, x, y - 1.3 * r);
      cairo_line_to(cr, x + 1.15 * r, y + 0.7 * r);
      cairo_line_to(cr, x - 1.15 * r, y + 0.7 * r);
      cairo_close_path(cr);
      break;
  }
}

void draw_markers(const Canvas& c, const Series& s, const std::vector<double>& xs,
                  const std::vector<double>& ys) {
  cairo_t* cr = c.cr();
  const double r = s.line ? 3.2 : 4.0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    if (!std::isfinite(xs[i]) || !std::isfinite(ys[i])) continue;
    marker_path(cr, s.marker, xs[i], ys[i], r);
  }
  c.set_colour(s.colour);
  cairo_fill_preserve(cr);
  c.set_colour({255, 255, 255});
  cairo_set_line_width(cr, 0.8);
  cairo_stroke(cr);
}

void draw_line(const Canvas& c, const Series& s, const std::vector<double>& xs,
               const std::vector<double>& ys) {
  cairo_t* cr = c.cr();
  bool pen = false;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    if (!std::isfinite(xs[i]) || !std::isfinite(ys[i])) {
      pen = false;
      continue;
    }
    if (pen) cairo_line_to(cr, xs[i], ys[i]);
    else cairo_move_to(cr, xs[i], ys[i]);
    pen = true;
  }
  c.set_colour(s.colour);
  cairo_set_line_width(cr, 2.0);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  if (s.dashed) {
    const double dash[] = {7.0, 4.0};
    cairo_set_dash(cr, dash, 2, 0);
  }
  cairo_stroke(cr);
  cairo_set_dash(cr, nullptr, 0, 0);
}

/// Legend box corner: of the four corners of the plot area, the one covering the fewest data points
/// (ties keep the earlier: top-right, top-left, bottom-right, bottom-left).
std::pair<double, double> legend_corner(const Frame& F, const std::vector<Series>& series, double box_w,
                                        double box_h) {
  const double xs[4] = {F.right - 8 - box_w, F.left + 8, F.right - 8 - box_w, F.left + 8};
  const double ys[4] = {F.top + 8, F.top + 8, F.bottom - 8 - box_h, F.bottom - 8 - box_h};
  int best = 0;
  long best_count = -1;
  for (int c = 0; c < 4; ++c) {
    long count = 0;
    for (const Series& s : series)
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        // Sample each segment at a few points so lines crossing the box count too.
        const int samples = (s.line && i + 1 < s.x.size()) ? 8 : 1;
        for (int k = 0; k < samples; ++k) {
          const double f = double(k) / samples;
          const double x = samples > 1 ? s.x[i] + f * (s.x[i + 1] - s.x[i]) : s.x[i];
          const double y = samples > 1 ? s.y[i] + f * (s.y[i + 1] - s.y[i]) : s.y[i];
          if (!std::isfinite(x) || !std::isfinite(y)) continue;
          const double px = F.px(x), py = F.py(y);
          count += px >= xs[c] - 4 && px <= xs[c] + box_w + 4 && py >= ys[c] - 4 && py <= ys[c] + box_h + 4;
        }
      }
    if (best_count < 0 || count < best_count) {
      best = c;
      best_count = count;
    }
  }
  return {xs[best], ys[best]};
}

}  // namespace

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return {lo};
  const double step = nice_step((hi - lo) / std::max(target, 1));
  std::vector<double> ticks;
  const double first = std::ceil(lo / step - 1e-9);
  for (double k = first;; k += 1.0) {
    double v = k * step;
    if (v > hi + 1e-9 * step) break;
    if (std::abs(v) < 1e-12 * step) v = 0.0;
    ticks.push_back(v);
  }
  if (ticks.size() < 2) return {lo, hi};
  return ticks;
}

std::string tick_label(double value, double step) {
  char buf[40];
  const double mag = std::max(std::abs(value), std::abs(step));
  if (mag >= 1e6 || (step > 0 && step < 1e-4)) {
    std::snprintf(buf, sizeof buf, "%.3g", value);
    return buf;
  }
  int decimals = 0;
  if (step > 0) decimals = std::max(0, int(std::ceil(-std::log10(step) - 1e-9)));
  // Steps like 0.25 or 2.5 need one more digit than their power of ten.
  const double scaled = step * std::pow(10.0, decimals);
  if (std::abs(scaled - std::round(scaled)) > 1e-6) ++decimals;
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  std::string s = buf;
  if (s.find_first_not_of("-0.") == std::string::npos && s[0] == '-') s.erase(0, 1);  // no "-0"
  return s;
}

Frame line_plot_frame(const std::vector<Series>& series, const PlotSpec& spec) {
  const Canvas measure(Format::kPng, 1, 1, "");
  return make_layout(series, spec, measure).frame;
}

std::string line_plot(const std::vector<Series>& series, const PlotSpec& spec, Format format) {
  Layout L;
  {
    const Canvas measure(Format::kPng, 1, 1, "");
    L = make_layout(series, spec, measure);
  }
  const Frame& F = L.frame;
  Canvas c(format, L.width, L.height, spec.title);
  cairo_t* cr = c.cr();
  // Grid, frame, ticks and tick labels.
  cairo_set_line_width(cr, 1.0);
  for (double t : L.x.ticks) {
    const double x = snap(F.px(t));
    cairo_move_to(cr, x, F.top);
    cairo_line_to(cr, x, F.bottom);
  }
  for (double t : L.y.ticks) {
    const double y = snap(F.py(t));
    cairo_move_to(cr, F.left, y);
    cairo_line_to(cr, F.right, y);
  }
  c.set_colour(kGrid);
  cairo_stroke(cr);
  for (double t : L.x.ticks) {
    const double x = snap(F.px(t));
    cairo_move_to(cr, x, F.bottom);
    cairo_line_to(cr, x, F.bottom + kTick);
  }
  for (double t : L.y.ticks) {
    const double y = snap(F.py(t));
    cairo_move_to(cr, F.left - kTick, y);
    cairo_line_to(cr, F.left, y);
  }
  cairo_rectangle(cr, snap(F.left), snap(F.top), std::round(F.right - F.left), std::round(F.bottom - F.top));
  c.set_colour(kBlack);
  cairo_stroke(cr);
  for (double t : L.x.ticks)
    c.text(F.px(t), F.bottom + kTick + 4, tick_label(t, L.x.step), kTickFont, HAlign::kCentre, VAlign::kTop);
  for (double t : L.y.ticks)
    c.text(F.left - kTick - 4, F.py(t), tick_label(t, L.y.step), kTickFont, HAlign::kRight, VAlign::kMiddle);
  // Title and axis labels.
  if (!spec.title.empty())
    c.text(0.5 * (F.left + F.right), 14, spec.title, kTitleFont, HAlign::kCentre, VAlign::kTop, kBlack, true);
  if (!spec.x_label.empty())
    c.text(0.5 * (F.left + F.right), L.height - 12, spec.x_label, kLabelFont, HAlign::kCentre, VAlign::kBottom);
  if (!spec.y_label.empty())
    c.text(12, 0.5 * (F.top + F.bottom), spec.y_label, kLabelFont, HAlign::kCentre, VAlign::kTop, kBlack,
           false, true);
  // Curves and markers, clipped to the plot area.
  cairo_save(cr);
  cairo_rectangle(cr, F.left + 0.5, F.top + 0.5, F.right - F.left - 1, F.bottom - F.top - 1);
  cairo_clip(cr);
  for (const Series& s : series) {
    std::vector<double> xs(s.x.size()), ys(s.y.size());
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      xs[i] = std::isfinite(s.x[i]) ? F.px(s.x[i]) : NAN;
      ys[i] = std::isfinite(s.y[i]) ? F.py(s.y[i]) : NAN;
    }
    if (s.line) draw_line(c, s, xs, ys);
    if (s.markers) draw_markers(c, s, xs, ys);
  }
  cairo_restore(cr);
  // Legend.
  double max_w = 0;
  int n = 0;
  for (const Series& s : series)
    if (!s.label.empty()) {
      ++n;
      max_w = std::max(max_w, c.text_width(s.label, kLegendFont));
    }
  if (n > 0) {
    const double row = 18, box_w = max_w + 50, box_h = n * row + 8;
    const auto [bx, by] = legend_corner(F, series, box_w, box_h);
    cairo_rectangle(cr, snap(bx), snap(by), std::round(box_w), std::round(box_h));
    c.set_colour({255, 255, 255}, 0.9);
    cairo_fill_preserve(cr);
    c.set_colour(kFrameGrey);
    cairo_set_line_width(cr, 1.0);
    cairo_stroke(cr);
    int k = 0;
    for (const Series& s : series) {
      if (s.label.empty()) continue;
      const double y = by + 4 + (k + 0.5) * row;
      const std::vector<double> lx{bx + 8, bx + 36}, ly{y, y};
      if (s.line) draw_line(c, s, lx, ly);
      if (s.markers) draw_markers(c, s, {bx + 22}, {y});
      c.text(bx + 42, y, s.label, kLegendFont, HAlign::kLeft, VAlign::kMiddle);
      ++k;
    }
  }
  return c.finish();
}

}  // namespace fgs::plot
