#pragma once
/// The drawing surface shared by the plot module's figures (internal to src/plot): one Cairo surface
/// per figure, PNG, SVG or PDF, and text that stays text.
///
/// Cairo's SVG surface writes text as glyph outlines. So that an SVG figure's labels can be found,
/// selected and read by screen readers, Canvas records every label and adds it to the SVG as
/// transparent <text> at the same place, plus a <title>.
#include <cairo.h>

#include <string>
#include <string_view>
#include <vector>

#include "plot/colour.hpp"
#include "plot/format.hpp"

namespace fgs::plot {

/// The figures' font (Debian fonts-dejavu-core; fontconfig substitutes another sans face without it).
inline constexpr const char* kFontFamily = "DejaVu Sans";

enum class HAlign { kLeft, kCentre, kRight };
enum class VAlign { kBaseline, kTop, kMiddle, kBottom };

class Canvas {
 public:
  /// A white width x height canvas [pixels; points in PDF]; `title` names the document.
  Canvas(Format format, int width, int height, std::string title);
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;
  ~Canvas();

  cairo_t* cr() const { return cr_; }
  int width() const { return w_; }
  int height() const { return h_; }
  void set_colour(Rgb c, double alpha = 1.0) const;

  /// Advance width of `s` at font size `size` [pixels].
  double text_width(const std::string& s, double size, bool bold = false) const;
  /// Draw `s` aligned on (x, y); `vertical` turns it 90 degrees counter-clockwise (reads upwards),
  /// the alignment then applying along and across the turned text.
  void text(double x, double y, const std::string& s, double size, HAlign h, VAlign v,
            Rgb colour = {0, 0, 0}, bool bold = false, bool vertical = false);

  /// Finish the document and return its bytes. Call once; nothing may be drawn afterwards.
  std::string finish();

 private:
  struct Label {
    double x, y;  // anchor after the vertical alignment (the baseline point)
    std::string text;
    double size;
    HAlign h;
    bool bold, vertical;
  };
  void select_font(double size, bool bold) const;
  std::string svg_with_text_layer(std::string svg) const;

  Format format_;
  int w_, h_;
  std::string title_;
  std::string bytes_;
  cairo_surface_t* surface_ = nullptr;
  cairo_t* cr_ = nullptr;
  std::vector<Label> labels_;
};

/// The image surface of PNG file bytes (the caller destroys it with cairo_surface_destroy). Throws
/// std::runtime_error if `bytes` is not a readable PNG.
cairo_surface_t* png_surface(std::string_view bytes);

/// `s` with &, <, > and " replaced by entities.
std::string xml_escape(const std::string& s);

}  // namespace fgs::plot
