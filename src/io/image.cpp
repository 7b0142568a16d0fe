#include "io/image.hpp"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

#include "io/font.hpp"

namespace fgs::io {

Image::Image(int w, int h, Rgb fill) : w_(std::max(w, 0)), h_(std::max(h, 0)) {
  px_.resize(std::size_t(w_) * std::size_t(h_) * 3);
  for (std::size_t i = 0; i < px_.size(); i += 3) {
    px_[i] = fill.r;
    px_[i + 1] = fill.g;
    px_[i + 2] = fill.b;
  }
}

void Image::set(int x, int y, Rgb c) {
  if (x < 0 || y < 0 || x >= w_ || y >= h_) return;
  const std::size_t i = (std::size_t(y) * std::size_t(w_) + std::size_t(x)) * 3;
  px_[i] = c.r;
  px_[i + 1] = c.g;
  px_[i + 2] = c.b;
}

Rgb Image::get(int x, int y) const {
  if (x < 0 || y < 0 || x >= w_ || y >= h_) throw std::out_of_range("Image::get outside the image");
  const std::size_t i = (std::size_t(y) * std::size_t(w_) + std::size_t(x)) * 3;
  return {px_[i], px_[i + 1], px_[i + 2]};
}

void Image::fill_rect(int x0, int y0, int x1, int y1, Rgb c) {
  if (x0 > x1) std::swap(x0, x1);
  if (y0 > y1) std::swap(y0, y1);
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, w_ - 1);
  y1 = std::min(y1, h_ - 1);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) set(x, y, c);
}

void Image::rect(int x0, int y0, int x1, int y1, Rgb c) {
  line(x0, y0, x1, y0, c);
  line(x1, y0, x1, y1, c);
  line(x1, y1, x0, y1, c);
  line(x0, y1, x0, y0, c);
}

void Image::line(int x0, int y0, int x1, int y1, Rgb c, int thickness) {
  thickness = std::max(thickness, 1);
  const int lo = -(thickness - 1) / 2;  // pen offsets lo .. lo + thickness - 1
  auto stamp = [&](int x, int y) {
    if (thickness == 1) {
      set(x, y, c);
      return;
    }
    fill_rect(x + lo, y + lo, x + lo + thickness - 1, y + lo + thickness - 1, c);
  };
  // Integer error-accumulation walk along the major axis.
  const int dx = std::abs(x1 - x0), sx = x0 < x1 ? 1 : -1;
  const int dy = -std::abs(y1 - y0), sy = y0 < y1 ? 1 : -1;
  int err = dx + dy;
  int x = x0, y = y0;
  while (true) {
    stamp(x, y);
    if (x == x1 && y == y1) break;
    const int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y += sy;
    }
  }
}

void Image::text(int x, int y, std::string_view s, Rgb c, int scale) {
  scale = std::max(scale, 1);
  int pen = x;
  for (char ch : s) {
    const Glyph& g = glyph(ch);
    for (int row = 0; row < kGlyphHeight; ++row)
      for (int col = 0; col < kGlyphWidth; ++col)
        if (g[row] & (1u << (kGlyphWidth - 1 - col)))
          fill_rect(pen + col * scale, y + row * scale, pen + (col + 1) * scale - 1,
                    y + (row + 1) * scale - 1, c);
    pen += kGlyphAdvance * scale;
  }
}

void Image::text_vertical(int x, int y, std::string_view s, Rgb c, int scale) {
  scale = std::max(scale, 1);
  const int total = text_width(s, scale);
  // Upright pixel at horizontal offset u and row r lands at (x + r, y + total - 1 - u): the start of
  // the string is at the bottom and the tops of the glyphs face left.
  int pen = 0;
  for (char ch : s) {
    const Glyph& g = glyph(ch);
    for (int row = 0; row < kGlyphHeight; ++row)
      for (int col = 0; col < kGlyphWidth; ++col)
        if (g[row] & (1u << (kGlyphWidth - 1 - col))) {
          const int u0 = pen + col * scale;
          fill_rect(x + row * scale, y + total - u0 - scale, x + (row + 1) * scale - 1,
                    y + total - u0 - 1, c);
        }
    pen += kGlyphAdvance * scale;
  }
}

void Image::blit(const Image& other, int x, int y) {
  for (int j = 0; j < other.height(); ++j)
    for (int i = 0; i < other.width(); ++i) set(x + i, y + j, other.get(i, j));
}

namespace {
void append_to_string(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  out->append(reinterpret_cast<const char*>(data), length);
}
void flush_nothing(png_structp) {}
}  // namespace

std::string encode_png(const Image& image) {
  if (image.width() <= 0 || image.height() <= 0)
    throw std::invalid_argument("encode_png: image has no pixels");
  std::string out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) throw std::runtime_error("encode_png: libpng initialisation failed");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    throw std::runtime_error("encode_png: libpng initialisation failed");
  }
  std::vector<png_bytep> rows(std::size_t(image.height()));
  auto* base = const_cast<std::uint8_t*>(image.pixels().data());
  for (int y = 0; y < image.height(); ++y) rows[y] = base + std::size_t(y) * std::size_t(image.width()) * 3;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error("encode_png: libpng failed");
  }
  png_set_write_fn(png, &out, append_to_string, flush_nothing);
  png_set_compression_level(png, 6);
  png_set_IHDR(png, info, png_uint_32(image.width()), png_uint_32(image.height()), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

Rgb colormap(double t) {
  // Anchors chosen for this project: each step raises lightness and turns the hue steadily
  // (indigo -> blue -> teal -> green -> yellow), so equal steps in t read as equal steps in value.
  struct Anchor {
    double t, r, g, b;
  };
  static constexpr Anchor kAnchors[] = {
      {0.00, 36, 16, 84},  {0.20, 50, 70, 156},  {0.40, 38, 126, 158},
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

}  // namespace fgs::io
