#pragma once
/// A built-in 5x7 bitmap font for printable ASCII (32..126), drawn for this project.
#include <array>
#include <cstdint>
#include <string_view>

namespace fgs::io {

/// Glyph cell width and height [pixels at scale 1]; characters advance by kGlyphAdvance.
constexpr int kGlyphWidth = 5;
constexpr int kGlyphHeight = 7;
constexpr int kGlyphAdvance = 6;

/// One glyph: 7 rows top to bottom; bit 4 of a row is the leftmost pixel, bit 0 the rightmost.
using Glyph = std::array<std::uint8_t, kGlyphHeight>;

/// The glyph of `c`; characters outside 32..126 map to '?'.
const Glyph& glyph(char c);

/// Width in pixels of `text` drawn at `scale` (0 for an empty string).
int text_width(std::string_view text, int scale = 1);
/// Height in pixels of one line drawn at `scale`.
inline int text_height(int scale = 1) { return kGlyphHeight * scale; }

}  // namespace fgs::io
