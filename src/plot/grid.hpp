#pragma once
/// A grid of figures with row and column labels: the paper's panel layout (rows = designs,
/// columns = days) built from the tissue maps of several runs.
#include <string>
#include <vector>

namespace fgs::plot {

/// A PNG of `cells` (rows of PNG file bytes; an empty string leaves its cell blank), each scaled to
/// `cell_width` pixels wide with its aspect kept, under `title`, with `column_labels` above the
/// columns and `row_labels` (read upwards) left of the rows. Throws std::invalid_argument when the
/// labels do not match the cells, std::runtime_error for bytes that are not a PNG.
std::string image_grid(const std::vector<std::vector<std::string>>& cells,
                       const std::vector<std::string>& row_labels,
                       const std::vector<std::string>& column_labels, const std::string& title,
                       int cell_width = 320);

}  // namespace fgs::plot
