#include <gtest/gtest.h>
#include <png.h>

#include <cmath>
#include <cstring>

#include "io/font.hpp"
#include "io/image.hpp"

using fgs::io::Image;
using fgs::io::Rgb;

namespace {
constexpr Rgb kWhite{255, 255, 255}, kRed{200, 0, 0};

int count_colour(const Image& img, Rgb c) {
  int n = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) n += img.get(x, y) == c;
  return n;
}

// Decode PNG bytes back to an RGB raster with libpng's simplified reader.
Image decode_png(const std::string& bytes) {
  png_image im;
  std::memset(&im, 0, sizeof im);
  im.version = PNG_IMAGE_VERSION;
  EXPECT_TRUE(png_image_begin_read_from_memory(&im, bytes.data(), bytes.size()));
  im.format = PNG_FORMAT_RGB;
  std::vector<std::uint8_t> buf(PNG_IMAGE_SIZE(im));
  EXPECT_TRUE(png_image_finish_read(&im, nullptr, buf.data(), 0, nullptr));
  Image out(int(im.width), int(im.height));
  for (int y = 0; y < out.height(); ++y)
    for (int x = 0; x < out.width(); ++x) {
      const std::size_t i = (std::size_t(y) * out.width() + x) * 3;
      out.set(x, y, {buf[i], buf[i + 1], buf[i + 2]});
    }
  return out;
}

double lightness(Rgb c) { return 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b; }
}  // namespace

TEST(Font, EveryPrintableGlyphExceptSpaceHasInkAndFitsItsCell) {
  for (int c = 33; c <= 126; ++c) {
    const auto& g = fgs::io::glyph(char(c));
    int ink = 0;
    for (auto row : g) {
      EXPECT_LT(row, 1u << fgs::io::kGlyphWidth);
      ink += __builtin_popcount(row);
    }
    EXPECT_GT(ink, 0) << "glyph " << char(c);
  }
  for (auto row : fgs::io::glyph(' ')) EXPECT_EQ(row, 0);
  // Characters outside the table fall back to '?'.
  EXPECT_EQ(fgs::io::glyph('\x01'), fgs::io::glyph('?'));
  // Distinct glyphs for letters that are easy to confuse.
  EXPECT_NE(fgs::io::glyph('O'), fgs::io::glyph('0'));
  EXPECT_NE(fgs::io::glyph('l'), fgs::io::glyph('1'));
  EXPECT_EQ(fgs::io::text_width("", 1), 0);
  EXPECT_EQ(fgs::io::text_width("ab", 1), 11);
  EXPECT_EQ(fgs::io::text_width("ab", 3), 33);
}

TEST(Image, SetGetAndOutOfRangeWritesAreIgnored) {
  Image img(4, 3, {1, 2, 3});
  EXPECT_EQ(img.width(), 4);
  EXPECT_EQ(img.height(), 3);
  EXPECT_EQ(img.pixels().size(), 4u * 3u * 3u);
  img.set(3, 2, kRed);
  img.set(-1, 0, kRed);
  img.set(4, 0, kRed);
  img.set(0, 3, kRed);
  EXPECT_EQ(img.get(3, 2), kRed);
  EXPECT_EQ(count_colour(img, kRed), 1);
  // Row-major from the top, rgb bytes.
  EXPECT_EQ(img.pixels()[(2 * 4 + 3) * 3], 200);
  EXPECT_THROW(img.get(4, 0), std::out_of_range);
}

TEST(Image, FillRectIsInclusiveAndClipped) {
  Image img(10, 10, kWhite);
  img.fill_rect(7, 8, 2, 3, kRed);  // corners in any order
  EXPECT_EQ(count_colour(img, kRed), 6 * 6);
  Image clipped(10, 10, kWhite);
  clipped.fill_rect(-5, -5, 1, 100, kRed);
  EXPECT_EQ(count_colour(clipped, kRed), 2 * 10);
}

TEST(Image, LinesHitBothEndsAndAreConnected) {
  for (int dx = -9; dx <= 9; dx += 3)
    for (int dy = -9; dy <= 9; dy += 2) {
      Image img(30, 30, kWhite);
      img.line(15, 15, 15 + dx, 15 + dy, kRed);
      EXPECT_EQ(img.get(15, 15), kRed);
      EXPECT_EQ(img.get(15 + dx, 15 + dy), kRed);
      // An 8-connected line has exactly max(|dx|,|dy|)+1 pixels.
      EXPECT_EQ(count_colour(img, kRed), std::max(std::abs(dx), std::abs(dy)) + 1);
    }
  Image thick(30, 30, kWhite);
  thick.line(5, 10, 20, 10, kRed, 3);
  // A 3-pixel square pen also extends one pixel beyond each end.
  EXPECT_EQ(count_colour(thick, kRed), 18 * 3);
}

TEST(Image, TextDrawsTheGlyphBitsAtScale) {
  Image img(40, 20, kWhite);
  img.text(2, 3, "E", kRed, 2);
  const auto& g = fgs::io::glyph('E');
  for (int row = 0; row < 7; ++row)
    for (int col = 0; col < 5; ++col) {
      const bool ink = g[row] & (1u << (4 - col));
      for (int s = 0; s < 4; ++s)
        EXPECT_EQ(img.get(2 + 2 * col + s % 2, 3 + 2 * row + s / 2) == kRed, ink);
    }
  Image vert(20, 40, kWhite);
  vert.text_vertical(3, 2, "E", kRed, 1);
  // Rotated counter-clockwise: upright (col,row) -> (3 + row, 2 + 4 - col).
  for (int row = 0; row < 7; ++row)
    for (int col = 0; col < 5; ++col)
      EXPECT_EQ(vert.get(3 + row, 2 + 4 - col) == kRed, bool(g[row] & (1u << (4 - col))));
}

TEST(Image, PngRoundTripsAndIsDeterministic) {
  Image img(37, 21, kWhite);
  for (int y = 0; y < 21; ++y)
    for (int x = 0; x < 37; ++x) img.set(x, y, {std::uint8_t(x * 7), std::uint8_t(y * 12), std::uint8_t(x ^ y)});
  img.text(1, 1, "Ti64 316L", {0, 0, 0});
  const std::string a = fgs::io::encode_png(img), b = fgs::io::encode_png(img);
  ASSERT_GT(a.size(), 8u);
  EXPECT_EQ(a.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(a, b);
  const Image back = decode_png(a);
  ASSERT_EQ(back.width(), 37);
  ASSERT_EQ(back.height(), 21);
  EXPECT_EQ(back.pixels(), img.pixels());
  EXPECT_THROW(fgs::io::encode_png(Image(0, 5)), std::invalid_argument);
}

TEST(Colormap, EndpointsClampingAndMonotoneLightness) {
  using fgs::io::colormap;
  EXPECT_EQ(colormap(-3.0), colormap(0.0));
  EXPECT_EQ(colormap(7.0), colormap(1.0));
  EXPECT_EQ(colormap(std::nan("")), (Rgb{128, 128, 128}));
  double prev = -1.0;
  for (int i = 0; i <= 200; ++i) {
    const double l = lightness(colormap(i / 200.0));
    EXPECT_GT(l, prev) << "at t = " << i / 200.0;
    prev = l;
  }
  // Wide dynamic range between the ends.
  EXPECT_GT(lightness(colormap(1.0)) - lightness(colormap(0.0)), 150.0);
}
