#include "plot/grid.hpp"

#include <algorithm>
#include <memory>
#include <stdexcept>

#include "plot/canvas.hpp"

namespace fgs::plot {

namespace {

using Surface = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;

}  // namespace

std::string image_grid(const std::vector<std::vector<std::string>>& cells,
                       const std::vector<std::string>& row_labels,
                       const std::vector<std::string>& column_labels, const std::string& title,
                       int cell_width) {
  if (cells.size() != row_labels.size()) throw std::invalid_argument("image_grid: one label per row");
  for (const auto& row : cells)
    if (row.size() != column_labels.size()) throw std::invalid_argument("image_grid: one label per column");
  if (cells.empty() || column_labels.empty() || cell_width < 1) throw std::invalid_argument("image_grid: empty grid");
  std::vector<std::vector<Surface>> images;
  double row_height = 0;  // the tallest scaled image
  for (const auto& row : cells) {
    images.emplace_back();
    for (const auto& png : row) {
      if (png.empty()) {
        images.back().emplace_back(nullptr, cairo_surface_destroy);
        continue;
      }
      Surface s(png_surface(png), cairo_surface_destroy);
      const double w = cairo_image_surface_get_width(s.get()), h = cairo_image_surface_get_height(s.get());
      row_height = std::max(row_height, h * cell_width / std::max(1.0, w));
      images.back().push_back(std::move(s));
    }
  }
  const double gap = 8, left = 36, top = 64, label_size = 15;
  const int width = int(left + column_labels.size() * (cell_width + gap) + gap);
  const int height = int(top + cells.size() * (row_height + gap) + gap);
  Canvas c(Format::kPng, width, height, title);
  c.text(width / 2.0, 24, title, 18, HAlign::kCentre, VAlign::kMiddle, {0, 0, 0}, true);
  for (std::size_t j = 0; j < column_labels.size(); ++j)
    c.text(left + j * (cell_width + gap) + cell_width / 2.0, top - 14, column_labels[j], label_size,
           HAlign::kCentre, VAlign::kMiddle, {0, 0, 0}, true);
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const double y = top + i * (row_height + gap);
    c.text(left / 2.0, y + row_height / 2.0, row_labels[i], label_size, HAlign::kCentre, VAlign::kMiddle,
           {0, 0, 0}, true, true);
    for (std::size_t j = 0; j < column_labels.size(); ++j) {
      cairo_surface_t* s = images[i][j].get();
      if (!s) continue;
      const double scale = cell_width / std::max(1.0, double(cairo_image_surface_get_width(s)));
      cairo_save(c.cr());
      cairo_translate(c.cr(), left + j * (cell_width + gap), y);
      cairo_scale(c.cr(), scale, scale);
      cairo_set_source_surface(c.cr(), s, 0, 0);
      cairo_pattern_set_filter(cairo_get_source(c.cr()), CAIRO_FILTER_GOOD);
      cairo_paint(c.cr());
      cairo_restore(c.cr());
    }
  }
  return c.finish();
}

}  // namespace fgs::plot
