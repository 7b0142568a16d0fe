#pragma once
/// Colours of the figures: 8-bit RGB, the project's scalar colour map and a categorical palette.
#include <cstdint>
#include <string>

namespace fgs::plot {

/// 8-bit RGB colour.
struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

/// A perceptually ordered colour map for t in [0, 1] (clamped; NaN gives mid grey): lightness rises
/// monotonically from deep indigo through blue, teal and green to light yellow.
Rgb colormap(double t);

/// Colour k of a ten-colour categorical palette (cycles for k >= 10).
Rgb category_colour(std::size_t k);

/// "#rrggbb".
std::string hex(Rgb c);

}  // namespace fgs::plot
