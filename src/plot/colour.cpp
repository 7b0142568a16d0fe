#include "plot/colour.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>

namespace fgs::plot {

Rgb colormap(double t) {
  // Anchors chosen for this project: each step raises lightness and turns the hue steadily
  // (indigo -> blue -> teal -> green -> yellow), so equal steps in t read as equal steps in value.
  struct Anchor {
    double t, r, g, b;
  };
  static constexpr Anchor kAnchors[] = {
      {0.00, 36, 16, 84},   {0.20, 50, 70, 156},  {0.40, 38, 126, 158},
      {0.60, 46, 172, 128}, {0.80, 148, 206, 74}, {1.00, 250, 234, 96},
  };
  if (std::isnan(t)) return {128, 128, 128};
  t = std::clamp(t, 0.0, 1.0);
  std::size_t k = 1;
  while (k + 1 < std::size(kAnchors) && t > kAnchors[k].t) ++k;
  const Anchor& a = kAnchors[k - 1];
  const Anchor& b = kAnchors[k];
  const double f = (t - a.t) / (b.t - a.t);
  auto mix = [f](double u, double v) { return std::uint8_t(std::lround(u + f * (v - u))); };
  return {mix(a.r, b.r), mix(a.g, b.g), mix(a.b, b.b)};
}

Rgb category_colour(std::size_t k) {
  static constexpr Rgb kColours[] = {{31, 119, 180}, {214, 39, 40},  {44, 160, 44},  {255, 127, 14},
                                     {148, 103, 189}, {140, 86, 75}, {227, 119, 194}, {127, 127, 127},
                                     {188, 189, 34},  {23, 190, 207}};
  return kColours[k % std::size(kColours)];
}

std::string hex(Rgb c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c.r, c.g, c.b);
  return buf;
}

}  // namespace fgs::plot
