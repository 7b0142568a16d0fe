#include "plot/canvas.hpp"

#include <cairo-pdf.h>
#include <cairo-svg.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <sstream>
#include <stdexcept>

namespace fgs::plot {

namespace {

cairo_status_t append_bytes(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

struct Reader {
  std::string_view bytes;
  std::size_t at = 0;
};

cairo_status_t read_bytes(void* closure, unsigned char* data, unsigned int length) {
  auto* r = static_cast<Reader*>(closure);
  if (r->bytes.size() - r->at < length) return CAIRO_STATUS_READ_ERROR;
  std::memcpy(data, r->bytes.data() + r->at, length);
  r->at += length;
  return CAIRO_STATUS_SUCCESS;
}

void check(cairo_status_t status, const char* what) {
  if (status != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error(std::string(what) + ": " + cairo_status_to_string(status));
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

/// Cairo numbers some SVG ids (surfaces, images, patterns) by a process-wide counter. Renumber every
/// `<word><digits>` id in order of first appearance, so that the same figure gives the same bytes
/// whatever was drawn before it in the process.
std::string renumber_ids(const std::string& svg) {
  static const char* const kWords[] = {"surface", "image", "pattern", "source", "mask", "filter"};
  std::map<std::string, int> next;               // word -> next number
  std::map<std::string, std::string> renamed;   // old id -> new id
  std::string out;
  out.reserve(svg.size());
  for (std::size_t i = 0; i < svg.size();) {
    const char c = svg[i];
    out += c;
    ++i;
    if (c != '"' && c != '#') continue;
    for (const char* w : kWords) {
      const std::size_t n = std::strlen(w);
      if (svg.compare(i, n, w) != 0) continue;
      std::size_t j = i + n;
      while (j < svg.size() && std::isdigit(static_cast<unsigned char>(svg[j]))) ++j;
      if (j == i + n || j >= svg.size() || (svg[j] != '"' && svg[j] != ')')) break;
      const std::string old = svg.substr(i, j - i);
      auto it = renamed.find(old);
      if (it == renamed.end()) it = renamed.emplace(old, w + std::to_string(++next[w])).first;
      out += it->second;
      i = j;
      break;
    }
  }
  return out;
}

}  // namespace

const char* extension(Format format) {
  switch (format) {
    case Format::kPng: return "png";
    case Format::kSvg: return "svg";
    case Format::kPdf: return "pdf";
  }
  return "";
}

std::string xml_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

Canvas::Canvas(Format format, int width, int height, std::string title)
    : format_(format), w_(std::max(width, 1)), h_(std::max(height, 1)), title_(std::move(title)) {
  switch (format_) {
    case Format::kPng:
      surface_ = cairo_image_surface_create(CAIRO_FORMAT_RGB24, w_, h_);
      break;
    case Format::kSvg:
      surface_ = cairo_svg_surface_create_for_stream(append_bytes, &bytes_, w_, h_);
      cairo_svg_surface_set_document_unit(surface_, CAIRO_SVG_UNIT_PX);
      break;
    case Format::kPdf:
      surface_ = cairo_pdf_surface_create_for_stream(append_bytes, &bytes_, w_, h_);
      cairo_pdf_surface_set_metadata(surface_, CAIRO_PDF_METADATA_TITLE, title_.c_str());
      cairo_pdf_surface_set_metadata(surface_, CAIRO_PDF_METADATA_CREATOR, "fgscaffold");
      break;
  }
  check(cairo_surface_status(surface_), "cairo surface");
  cr_ = cairo_create(surface_);
  check(cairo_status(cr_), "cairo context");
  // Unhinted metrics: text advances, and so the layout, are the same on every surface.
  cairo_font_options_t* fo = cairo_font_options_create();
  cairo_font_options_set_hint_metrics(fo, CAIRO_HINT_METRICS_OFF);
  cairo_font_options_set_hint_style(fo, CAIRO_HINT_STYLE_NONE);
  cairo_font_options_set_antialias(fo, CAIRO_ANTIALIAS_GRAY);
  cairo_set_font_options(cr_, fo);
  cairo_font_options_destroy(fo);
  cairo_set_source_rgb(cr_, 1, 1, 1);
  cairo_paint(cr_);
}

Canvas::~Canvas() {
  if (cr_) cairo_destroy(cr_);
  if (surface_) cairo_surface_destroy(surface_);
}

void Canvas::set_colour(Rgb c, double alpha) const {
  cairo_set_source_rgba(cr_, c.r / 255.0, c.g / 255.0, c.b / 255.0, alpha);
}

void Canvas::select_font(double size, bool bold) const {
  cairo_select_font_face(cr_, kFontFamily, CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr_, size);
}

double Canvas::text_width(const std::string& s, double size, bool bold) const {
  if (s.empty()) return 0;
  select_font(size, bold);
  cairo_text_extents_t e;
  cairo_text_extents(cr_, s.c_str(), &e);
  return e.x_advance;
}

void Canvas::text(double x, double y, const std::string& s, double size, HAlign h, VAlign v,
                  Rgb colour, bool bold, bool vertical) {
  if (s.empty()) return;
  const double w = text_width(s, size, bold);
  // Offsets in the text's own frame: u along the text, b from the anchor down to the baseline
  // (cap height of DejaVu Sans ~0.73 em, descender ~0.24 em).
  const double u = h == HAlign::kLeft ? 0 : h == HAlign::kCentre ? -0.5 * w : -w;
  const double b = v == VAlign::kBaseline ? 0
                   : v == VAlign::kTop    ? 0.76 * size
                   : v == VAlign::kMiddle ? 0.36 * size
                                          : -0.24 * size;
  cairo_save(cr_);
  cairo_translate(cr_, x, y);
  if (vertical) cairo_rotate(cr_, -M_PI / 2);
  set_colour(colour);
  cairo_move_to(cr_, u, b);
  cairo_show_text(cr_, s.c_str());
  cairo_restore(cr_);
  // Anchor of the SVG <text>: the point (0, b) of the text frame, mapped back.
  const double ax = vertical ? x + b : x, ay = vertical ? y : y + b;
  labels_.push_back({ax, ay, s, size, h, bold, vertical});
}

std::string Canvas::svg_with_text_layer(std::string svg) const {
  std::ostringstream layer;
  layer << "<g font-family=\"" << kFontFamily << ", sans-serif\" fill=\"#000000\" fill-opacity=\"0\">\n";
  for (const Label& l : labels_) {
    const char* anchor = l.h == HAlign::kLeft ? "start" : l.h == HAlign::kCentre ? "middle" : "end";
    layer << "<text x=\"" << num(l.x) << "\" y=\"" << num(l.y) << "\" font-size=\"" << num(l.size)
          << "\" text-anchor=\"" << anchor << '"';
    if (l.bold) layer << " font-weight=\"bold\"";
    if (l.vertical) layer << " transform=\"rotate(-90 " << num(l.x) << ' ' << num(l.y) << ")\"";
    layer << '>' << xml_escape(l.text) << "</text>\n";
  }
  layer << "</g>\n";
  const auto close = svg.rfind("</svg>");
  if (close == std::string::npos) throw std::runtime_error("cairo SVG output has no </svg>");
  svg.insert(close, layer.str());
  if (!title_.empty()) {
    const auto open = svg.find("<svg");
    const auto end = open == std::string::npos ? open : svg.find('>', open);
    if (end != std::string::npos) svg.insert(end + 1, "\n<title>" + xml_escape(title_) + "</title>");
  }
  return svg;
}

std::string Canvas::finish() {
  if (!cr_) throw std::logic_error("Canvas::finish called twice");
  check(cairo_status(cr_), "cairo drawing");
  cairo_destroy(cr_);
  cr_ = nullptr;
  if (format_ == Format::kPng) {
    cairo_surface_flush(surface_);
    check(cairo_surface_write_to_png_stream(surface_, append_bytes, &bytes_), "cairo PNG");
  }
  cairo_surface_finish(surface_);
  check(cairo_surface_status(surface_), "cairo surface");
  cairo_surface_destroy(surface_);
  surface_ = nullptr;
  if (format_ == Format::kSvg) return svg_with_text_layer(renumber_ids(bytes_));
  return std::move(bytes_);
}

cairo_surface_t* png_surface(std::string_view bytes) {
  Reader reader{bytes};
  cairo_surface_t* s = cairo_image_surface_create_from_png_stream(read_bytes, &reader);
  const cairo_status_t status = cairo_surface_status(s);
  if (status != CAIRO_STATUS_SUCCESS) {
    cairo_surface_destroy(s);
    throw std::runtime_error(std::string("not a readable PNG: ") + cairo_status_to_string(status));
  }
  return s;
}

Raster read_png(std::string_view bytes) {
  cairo_surface_t* s = png_surface(bytes);
  cairo_surface_flush(s);
  Raster r;
  r.width = cairo_image_surface_get_width(s);
  r.height = cairo_image_surface_get_height(s);
  const cairo_format_t f = cairo_image_surface_get_format(s);
  const int stride = cairo_image_surface_get_stride(s);
  const unsigned char* data = cairo_image_surface_get_data(s);
  r.pixels.resize(std::size_t(r.width) * std::size_t(r.height));
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x) {
      Rgb& out = r.pixels[std::size_t(y) * std::size_t(r.width) + std::size_t(x)];
      if (f == CAIRO_FORMAT_A8) {
        const int a = data[std::size_t(y) * stride + x];
        out = {std::uint8_t(255 - a), std::uint8_t(255 - a), std::uint8_t(255 - a)};
        continue;
      }
      std::uint32_t p;
      std::memcpy(&p, data + std::size_t(y) * stride + std::size_t(x) * 4, 4);
      const int a = f == CAIRO_FORMAT_ARGB32 ? int(p >> 24) : 255;
      // Premultiplied colour over a white background.
      auto over_white = [a](int c) { return std::uint8_t(std::min(255, c + 255 - a)); };
      out = {over_white(int((p >> 16) & 255)), over_white(int((p >> 8) & 255)), over_white(int(p & 255))};
    }
  cairo_surface_destroy(s);
  return r;
}

}  // namespace fgs::plot
