#pragma once
/// RGB raster images, line and text drawing, PNG encoding and a colour map.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace fgs::io {

/// 8-bit RGB colour.
struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

/// An RGB raster of width x height pixels; row 0 is the top, x grows to the right.
class Image {
 public:
  /// A w x h image filled with `fill`; w, h >= 0.
  Image(int w, int h, Rgb fill = {255, 255, 255});
  int width() const { return w_; }
  int height() const { return h_; }
  /// Set pixel (x, y); ignored outside the image.
  void set(int x, int y, Rgb c);
  /// Pixel (x, y); requires 0 <= x < width, 0 <= y < height.
  Rgb get(int x, int y) const;
  /// Fill the rectangle with corners (x0, y0) and (x1, y1), both inclusive, clipped to the image.
  void fill_rect(int x0, int y0, int x1, int y1, Rgb c);
  /// Outline of the same rectangle, one pixel wide.
  void rect(int x0, int y0, int x1, int y1, Rgb c);
  /// Straight line from (x0, y0) to (x1, y1), both ends included; `thickness` pixels wide (square pen).
  void line(int x0, int y0, int x1, int y1, Rgb c, int thickness = 1);
  /// Text with its top-left corner at (x, y) in the built-in 5x7 font, each font pixel scale x scale.
  void text(int x, int y, std::string_view s, Rgb c, int scale = 1);
  /// Text rotated 90 degrees counter-clockwise (reads bottom to top); (x, y) is the top-left corner of
  /// its bounding box, which is text_height(scale) wide and text_width(s, scale) tall.
  void text_vertical(int x, int y, std::string_view s, Rgb c, int scale = 1);
  /// Paste `other` with its top-left corner at (x, y), clipped.
  void blit(const Image& other, int x, int y);
  /// Raw pixels, row by row from the top, 3 bytes (r, g, b) per pixel: width*height*3 bytes.
  const std::vector<std::uint8_t>& pixels() const { return px_; }

 private:
  int w_, h_;
  std::vector<std::uint8_t> px_;
};

/// PNG file bytes of `image` (8-bit RGB, no time stamp: same image, same bytes).
std::string encode_png(const Image& image);

/// A perceptually ordered colour map for t in [0, 1] (clamped; NaN gives mid grey): lightness rises
/// monotonically from deep indigo through blue, teal and green to light yellow.
Rgb colormap(double t);

}  // namespace fgs::io
