#include "io/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "io/font.hpp"
#include "io/xml.hpp"

namespace fgs::io {

namespace {

constexpr Rgb kBlack{0, 0, 0};
constexpr Rgb kGridGrey{225, 225, 225};
constexpr Rgb kFrameGrey{90, 90, 90};
constexpr Rgb kBackgroundGrey{215, 215, 215};
constexpr Rgb kNanGrey{70, 70, 70};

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

/// Axis range and ticks: fixed bounds are kept, free bounds widened to the enclosing tick.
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
  const double step = nice_step((hi - lo) / 6.0);
  if (!fixed_lo) lo = std::floor(lo / step + 1e-9) * step;
  if (!fixed_hi) hi = std::ceil(hi / step - 1e-9) * step;
  Axis a;
  a.lo = lo;
  a.hi = hi;
  a.ticks = nice_ticks(lo, hi);
  a.step = a.ticks.size() >= 2 ? a.ticks[1] - a.ticks[0] : hi - lo;
  return a;
}

/// Pixel layout shared by the raster and SVG plots.
struct Layout {
  int width, height;
  int left, right, top, bottom;  // plot area edges [pixels], inclusive
  Axis x, y;
  double px(double v) const { return left + (v - x.lo) / (x.hi - x.lo) * (right - left); }
  double py(double v) const { return bottom - (v - y.lo) / (y.hi - y.lo) * (bottom - top); }
};

Layout make_layout(const std::vector<Series>& series, const PlotSpec& spec) {
  for (const Series& s : series)
    if (s.x.size() != s.y.size()) throw std::invalid_argument("line_plot: series '" + s.label +
                                                              "' has x and y of different lengths");
  Layout L;
  L.width = std::max(spec.width, 200);
  L.height = std::max(spec.height, 150);
  L.x = make_axis(data_range(series, true), spec.x_min, spec.x_max);
  L.y = make_axis(data_range(series, false), spec.y_min, spec.y_max);
  int label_w = 0;
  for (double t : L.y.ticks) label_w = std::max(label_w, text_width(tick_label(t, L.y.step)));
  L.left = 30 + label_w + 10;
  L.right = L.width - 25;
  L.top = spec.title.empty() ? 20 : 40;
  L.bottom = L.height - 50;
  return L;
}

/// Liang-Barsky clip of segment (x0,y0)-(x1,y1) to [xl,xr] x [yt,yb]; false if nothing is left.
bool clip(double& x0, double& y0, double& x1, double& y1, double xl, double xr, double yt, double yb) {
  double t0 = 0, t1 = 1;
  const double dx = x1 - x0, dy = y1 - y0;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {x0 - xl, xr - x0, y0 - yt, yb - y0};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] < 0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0) t0 = std::max(t0, t);
    else t1 = std::min(t1, t);
  }
  if (t0 > t1) return false;
  const double ax = x0 + t0 * dx, ay = y0 + t0 * dy;
  x1 = x0 + t1 * dx;
  y1 = y0 + t1 * dy;
  x0 = ax;
  y0 = ay;
  return true;
}


std::string hex(Rgb c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c.r, c.g, c.b);
  return buf;
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

int legend_entries(const std::vector<Series>& series, int* max_w) {
  int n = 0;
  *max_w = 0;
  for (const Series& s : series)
    if (!s.label.empty()) {
      ++n;
      *max_w = std::max(*max_w, text_width(s.label));
    }
  return n;
}

/// Legend box corner: of the four corners of the plot area, the one covering the fewest data points
/// (ties keep the earlier: top-right, top-left, bottom-right, bottom-left).
std::pair<int, int> legend_corner(const Layout& L, const std::vector<Series>& series, int box_w, int box_h) {
  const int xs[4] = {L.right - 8 - box_w, L.left + 8, L.right - 8 - box_w, L.left + 8};
  const int ys[4] = {L.top + 8, L.top + 8, L.bottom - 8 - box_h, L.bottom - 8 - box_h};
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
          const double px = L.px(x), py = L.py(y);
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
  if (s == "-0" || s.rfind("-0.", 0) == 0) {
    bool zero = s.find_first_not_of("-0.") == std::string::npos;
    if (zero) s.erase(0, 1);
  }
  return s;
}

Image line_plot(const std::vector<Series>& series, const PlotSpec& spec) {
  const Layout L = make_layout(series, spec);
  Image img(L.width, L.height);
  // Grid and ticks.
  for (double t : L.x.ticks) {
    const int x = int(std::lround(L.px(t)));
    img.line(x, L.top, x, L.bottom, kGridGrey);
    img.line(x, L.bottom, x, L.bottom + 4, kBlack);
    const std::string s = tick_label(t, L.x.step);
    img.text(x - text_width(s) / 2, L.bottom + 8, s, kBlack);
  }
  for (double t : L.y.ticks) {
    const int y = int(std::lround(L.py(t)));
    img.line(L.left, y, L.right, y, kGridGrey);
    img.line(L.left - 4, y, L.left, y, kBlack);
    const std::string s = tick_label(t, L.y.step);
    img.text(L.left - 8 - text_width(s), y - text_height() / 2, s, kBlack);
  }
  img.rect(L.left, L.top, L.right, L.bottom, kBlack);
  // Labels.
  if (!spec.title.empty())
    img.text(L.width / 2 - text_width(spec.title, 2) / 2, 12, spec.title, kBlack, 2);
  if (!spec.x_label.empty())
    img.text((L.left + L.right) / 2 - text_width(spec.x_label) / 2, L.height - 20, spec.x_label, kBlack);
  if (!spec.y_label.empty())
    img.text_vertical(10, (L.top + L.bottom) / 2 - text_width(spec.y_label) / 2, spec.y_label, kBlack);
  // Curves, clipped to the plot area.
  for (const Series& s : series) {
    if (s.line)
      for (std::size_t i = 0; i + 1 < s.x.size(); ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || !std::isfinite(s.x[i + 1]) ||
            !std::isfinite(s.y[i + 1]))
          continue;
        double x0 = L.px(s.x[i]), y0 = L.py(s.y[i]), x1 = L.px(s.x[i + 1]), y1 = L.py(s.y[i + 1]);
        if (!clip(x0, y0, x1, y1, L.left + 1, L.right - 1, L.top + 1, L.bottom - 1)) continue;
        img.line(int(std::lround(x0)), int(std::lround(y0)), int(std::lround(x1)), int(std::lround(y1)),
                 s.colour, 2);
      }
    if (s.markers)
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
        const int x = int(std::lround(L.px(s.x[i]))), y = int(std::lround(L.py(s.y[i])));
        if (x < L.left || x > L.right || y < L.top || y > L.bottom) continue;
        img.fill_rect(std::max(x - 2, L.left + 1), std::max(y - 2, L.top + 1), std::min(x + 2, L.right - 1),
                      std::min(y + 2, L.bottom - 1), s.colour);
      }
  }
  // Legend in the corner of the plot area that hides the least data.
  int max_w = 0;
  const int n = legend_entries(series, &max_w);
  if (n > 0) {
    const int row = 14, box_w = max_w + 40, box_h = n * row + 8;
    const auto [bx, by] = legend_corner(L, series, box_w, box_h);
    img.fill_rect(bx, by, bx + box_w, by + box_h, {255, 255, 255});
    img.rect(bx, by, bx + box_w, by + box_h, kFrameGrey);
    int k = 0;
    for (const Series& s : series) {
      if (s.label.empty()) continue;
      const int y = by + 4 + k * row + row / 2;
      if (s.line) img.line(bx + 6, y, bx + 26, y, s.colour, 2);
      if (s.markers) img.fill_rect(bx + 14, y - 2, bx + 18, y + 2, s.colour);
      img.text(bx + 32, y - text_height() / 2, s.label, kBlack);
      ++k;
    }
  }
  return img;
}

std::string line_plot_svg(const std::vector<Series>& series, const PlotSpec& spec) {
  const Layout L = make_layout(series, spec);
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << L.width << "\" height=\"" << L.height
    << "\" viewBox=\"0 0 " << L.width << ' ' << L.height << "\" font-family=\"sans-serif\" font-size=\"11\">\n"
    << "<defs><clipPath id=\"area\"><rect x=\"" << L.left << "\" y=\"" << L.top << "\" width=\""
    << (L.right - L.left) << "\" height=\"" << (L.bottom - L.top) << "\"/></clipPath></defs>\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
  for (double t : L.x.ticks) {
    const std::string x = num(L.px(t));
    o << "<line x1=\"" << x << "\" y1=\"" << L.top << "\" x2=\"" << x << "\" y2=\"" << L.bottom
      << "\" stroke=\"" << hex(kGridGrey) << "\"/>\n"
      << "<line x1=\"" << x << "\" y1=\"" << L.bottom << "\" x2=\"" << x << "\" y2=\"" << L.bottom + 4
      << "\" stroke=\"#000000\"/>\n"
      << "<text x=\"" << x << "\" y=\"" << L.bottom + 17 << "\" text-anchor=\"middle\">"
      << xml_escape(tick_label(t, L.x.step)) << "</text>\n";
  }
  for (double t : L.y.ticks) {
    const std::string y = num(L.py(t));
    o << "<line x1=\"" << L.left << "\" y1=\"" << y << "\" x2=\"" << L.right << "\" y2=\"" << y
      << "\" stroke=\"" << hex(kGridGrey) << "\"/>\n"
      << "<line x1=\"" << L.left - 4 << "\" y1=\"" << y << "\" x2=\"" << L.left << "\" y2=\"" << y
      << "\" stroke=\"#000000\"/>\n"
      << "<text x=\"" << L.left - 8 << "\" y=\"" << y << "\" text-anchor=\"end\" dominant-baseline=\"middle\">"
      << xml_escape(tick_label(t, L.y.step)) << "</text>\n";
  }
  o << "<rect x=\"" << L.left << "\" y=\"" << L.top << "\" width=\"" << (L.right - L.left) << "\" height=\""
    << (L.bottom - L.top) << "\" fill=\"none\" stroke=\"#000000\"/>\n";
  if (!spec.title.empty())
    o << "<text x=\"" << L.width / 2 << "\" y=\"26\" text-anchor=\"middle\" font-size=\"16\">"
      << xml_escape(spec.title) << "</text>\n";
  if (!spec.x_label.empty())
    o << "<text x=\"" << (L.left + L.right) / 2 << "\" y=\"" << L.height - 12 << "\" text-anchor=\"middle\">"
      << xml_escape(spec.x_label) << "</text>\n";
  if (!spec.y_label.empty()) {
    const int cy = (L.top + L.bottom) / 2;
    o << "<text x=\"16\" y=\"" << cy << "\" text-anchor=\"middle\" transform=\"rotate(-90 16 " << cy
      << ")\">" << xml_escape(spec.y_label) << "</text>\n";
  }
  o << "<g clip-path=\"url(#area)\">\n";
  for (const Series& s : series) {
    if (s.line) {
      std::string pts;
      auto flush = [&] {
        if (pts.find(' ') != std::string::npos)
          o << "<polyline fill=\"none\" stroke=\"" << hex(s.colour) << "\" stroke-width=\"2\" points=\""
            << pts << "\"/>\n";
        pts.clear();
      };
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
          flush();
          continue;
        }
        if (!pts.empty()) pts += ' ';
        pts += num(L.px(s.x[i])) + "," + num(L.py(s.y[i]));
      }
      flush();
    }
    if (s.markers)
      for (std::size_t i = 0; i < s.x.size(); ++i)
        if (std::isfinite(s.x[i]) && std::isfinite(s.y[i]))
          o << "<rect x=\"" << num(L.px(s.x[i]) - 2.5) << "\" y=\"" << num(L.py(s.y[i]) - 2.5)
            << "\" width=\"5\" height=\"5\" fill=\"" << hex(s.colour) << "\"/>\n";
  }
  o << "</g>\n";
  int max_w = 0;
  const int n = legend_entries(series, &max_w);
  if (n > 0) {
    const int row = 14, box_w = max_w + 40, box_h = n * row + 8;
    const auto [bx, by] = legend_corner(L, series, box_w, box_h);
    o << "<rect x=\"" << bx << "\" y=\"" << by << "\" width=\"" << box_w << "\" height=\"" << box_h
      << "\" fill=\"#ffffff\" stroke=\"" << hex(kFrameGrey) << "\"/>\n";
    int k = 0;
    for (const Series& s : series) {
      if (s.label.empty()) continue;
      const int y = by + 4 + k * row + row / 2;
      if (s.line)
        o << "<line x1=\"" << bx + 6 << "\" y1=\"" << y << "\" x2=\"" << bx + 26 << "\" y2=\"" << y
          << "\" stroke=\"" << hex(s.colour) << "\" stroke-width=\"2\"/>\n";
      if (s.markers)
        o << "<rect x=\"" << bx + 14 << "\" y=\"" << y - 2 << "\" width=\"5\" height=\"5\" fill=\""
          << hex(s.colour) << "\"/>\n";
      o << "<text x=\"" << bx + 32 << "\" y=\"" << y << "\" dominant-baseline=\"middle\">"
        << xml_escape(s.label) << "</text>\n";
      ++k;
    }
  }
  o << "</svg>\n";
  return o.str();
}

Image scalar_map(const std::vector<float>& values, int w, int h, double vmin, double vmax,
                 const std::string& title, const std::string& unit, int pixels_per_cell,
                 const std::vector<std::uint8_t>* mask) {
  if (w <= 0 || h <= 0 || values.size() != std::size_t(w) * std::size_t(h))
    throw std::invalid_argument("scalar_map: values must have w*h entries");
  if (mask && mask->size() != values.size())
    throw std::invalid_argument("scalar_map: mask must have w*h entries");
  if (!(vmax > vmin)) vmax = vmin + 1.0;
  const int ppc = std::max(pixels_per_cell, 1);
  const int mw = w * ppc, mh = h * ppc;
  const int margin = 10, top = title.empty() ? margin : 30;
  const int bar_h = std::max(mh, 120), bar_w = 18;
  const std::vector<double> ticks = nice_ticks(vmin, vmax, 6);
  const double step = ticks.size() >= 2 ? ticks[1] - ticks[0] : vmax - vmin;
  int label_w = text_width(unit);
  for (double t : ticks) label_w = std::max(label_w, text_width(tick_label(t, step)));
  const int bar_x = margin + mw + 16;
  const int width = std::max(bar_x + bar_w + 8 + label_w + margin, text_width(title, 2) + 2 * margin);
  const int height = top + bar_h + 24;
  Image img(width, height);
  if (!title.empty()) img.text(margin, 8, title, kBlack, 2);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const std::size_t k = std::size_t(j) * std::size_t(w) + std::size_t(i);
      Rgb c;
      if (mask && (*mask)[k] == 0) c = kBackgroundGrey;
      else if (std::isnan(values[k])) c = kNanGrey;
      else c = colormap((values[k] - vmin) / (vmax - vmin));
      img.fill_rect(margin + i * ppc, top + j * ppc, margin + (i + 1) * ppc - 1, top + (j + 1) * ppc - 1, c);
    }
  // Colour bar: vmax at the top.
  for (int y = 0; y < bar_h; ++y) {
    const Rgb c = colormap(1.0 - (y + 0.5) / bar_h);
    img.line(bar_x, top + y, bar_x + bar_w - 1, top + y, c);
  }
  img.rect(bar_x - 1, top - 1, bar_x + bar_w, top + bar_h, kBlack);
  for (double t : ticks) {
    const int y = top + int(std::lround((vmax - t) / (vmax - vmin) * (bar_h - 1)));
    img.line(bar_x + bar_w, y, bar_x + bar_w + 3, y, kBlack);
    img.text(bar_x + bar_w + 6, std::clamp(y - 3, 0, height - 8), tick_label(t, step), kBlack);
  }
  img.text(bar_x, top + bar_h + 8, unit, kBlack);
  return img;
}

Image category_map(const std::vector<std::uint8_t>& codes, int w, int h, const std::vector<Rgb>& palette,
                   const std::vector<std::string>& legend_names, const std::string& title,
                   int pixels_per_cell) {
  if (w <= 0 || h <= 0 || codes.size() != std::size_t(w) * std::size_t(h))
    throw std::invalid_argument("category_map: codes must have w*h entries");
  const int ppc = std::max(pixels_per_cell, 1);
  const int mw = w * ppc, mh = h * ppc;
  const int margin = 10, top = title.empty() ? margin : 30, row = 16;
  int names_w = 0, entries = 0;
  for (std::size_t i = 0; i < legend_names.size() && i < palette.size(); ++i)
    if (!legend_names[i].empty()) {
      names_w = std::max(names_w, text_width(legend_names[i]));
      ++entries;
    }
  const int leg_x = margin + mw + 16;
  const int width = std::max(leg_x + (entries ? 18 + names_w : 0) + margin, text_width(title, 2) + 2 * margin);
  const int height = top + std::max(mh, entries * row) + margin;
  Image img(width, height);
  if (!title.empty()) img.text(margin, 8, title, kBlack, 2);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const std::uint8_t code = codes[std::size_t(j) * std::size_t(w) + std::size_t(i)];
      const Rgb c = code < palette.size() ? palette[code] : Rgb{255, 0, 255};
      img.fill_rect(margin + i * ppc, top + j * ppc, margin + (i + 1) * ppc - 1, top + (j + 1) * ppc - 1, c);
    }
  int k = 0;
  for (std::size_t i = 0; i < legend_names.size() && i < palette.size(); ++i) {
    if (legend_names[i].empty()) continue;
    const int y = top + k * row;
    img.fill_rect(leg_x, y, leg_x + 11, y + 11, palette[i]);
    img.rect(leg_x, y, leg_x + 11, y + 11, kFrameGrey);
    img.text(leg_x + 18, y + 2, legend_names[i], kBlack);
    ++k;
  }
  return img;
}

}  // namespace fgs::io
