#pragma once
/// Output formats of the figures and a PNG reader (for checks of rendered figures).
#include <string>
#include <string_view>
#include <vector>

#include "plot/colour.hpp"

namespace fgs::plot {

/// What a figure is rendered to: raster PNG, or vector SVG / PDF (same layout in all three).
enum class Format { kPng, kSvg, kPdf };

/// "png", "svg" or "pdf" (the file extension without its dot).
const char* extension(Format format);

/// Decoded RGB pixels of an image; row 0 is the top.
struct Raster {
  int width = 0, height = 0;
  std::vector<Rgb> pixels;  ///< width * height, row-major
  Rgb at(int x, int y) const { return pixels[std::size_t(y) * std::size_t(width) + std::size_t(x)]; }
};

/// Decode PNG file bytes (any colour type Cairo reads; transparency composited onto white). Throws
/// std::runtime_error if `bytes` is not a readable PNG.
Raster read_png(std::string_view bytes);

}  // namespace fgs::plot
