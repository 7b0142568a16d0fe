// fgscaffold panel <folder>: the paper's panel layout of tissue maps (rows = designs, columns = days,
// as in the paper's Figs. 4 and 5) from evaluate run folders inside <folder>.
//
//   fgscaffold panel results/paper/poro150 --rows axial_type1,axial_uniform,axial_type2 --plane xz
//       -> results/paper/poro150/panel_xz_axial_type1-axial_uniform-axial_type2.png
//
// Each cell is the run's own tissue map of that day and section (tissue_<plane>_day<NNN>.png, with
// its legend, scale bar and plane); a missing map leaves its cell blank and is named on stderr.
// --out names the panel file (default: inside <folder>).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "cli/option_checks.hpp"
#include "core/error.hpp"
#include "evaluate/evaluator.hpp"
#include "io/run_folder.hpp"
#include "plot/grid.hpp"

namespace fgs::cli {
namespace {

namespace fs = std::filesystem;

struct PanelOptions {
  std::vector<std::string> rows;  ///< run folders inside the input folder, top to bottom
  std::string plane = "xz";
  std::vector<int> days{30, 60, 90, 120, 150};
};

int run_panel(const CommonOptions& common, const PanelOptions& opt) {
  const fs::path dir = common.input;
  if (!fs::is_directory(dir)) throw core::InputError(common.input, "", "", "not a folder of run folders");
  for (const auto& r : opt.rows)
    if (r.empty() || r.find('/') != std::string::npos || r == "." || r == ".." || !fs::is_directory(dir / r))
      throw core::InputError("", "--rows", r, "must name a run folder inside " + dir.string());
  std::vector<std::vector<std::string>> cells;
  std::vector<std::string> columns;
  for (int d : opt.days) columns.push_back("day " + std::to_string(d));
  std::string stem = "panel_" + opt.plane;
  for (const auto& r : opt.rows) {
    stem += (&r == &opt.rows.front() ? "_" : "-") + r;
    cells.emplace_back();
    for (int d : opt.days) {
      char name[64];
      std::snprintf(name, sizeof name, "tissue_%s_day%03d.png", opt.plane.c_str(), d);
      const fs::path map = dir / r / name;
      if (fs::is_regular_file(map)) {
        cells.back().push_back(io::read_file(map));
      } else {
        cells.back().emplace_back();
        std::fprintf(stderr, "panel: %s not found, cell left blank\n", map.string().c_str());
      }
    }
  }
  const std::string title = "Tissue maps, " + std::string(opt.plane == "xz" ? "x-z" : "y-z") +
                            " sections through pore centres (paper colours)";
  const fs::path out = common.out.empty() ? dir / (stem + ".png") : fs::path(common.out);
  io::write_file_atomic(out, plot::image_grid(cells, opt.rows, columns, title));
  if (!common.quiet) std::printf("%s\n", out.string().c_str());
  return 0;
}

const bool registered = register_command(Command{
    "panel", "tissue maps of several evaluate runs in the paper's layout (the input is their folder)",
    [](CLI::App& app) -> Runner {
      auto opt = std::make_shared<PanelOptions>();
      app.add_option("--rows", opt->rows, "run folders inside the input folder, one row each (top first)")
          ->delimiter(',')->required();
      app.add_option("--plane", opt->plane, "section: xz or yz")
          ->check(one_of("--plane", {"xz", "yz"}))->capture_default_str();
      app.add_option("--days", opt->days, "days, one column each")
          ->delimiter(',')->check(integer_in("--days", 0, evaluate::Fidelity::kMaxHorizonDays))->capture_default_str();
      return [opt](const CommonOptions& common) { return run_panel(common, *opt); };
    }});

}  // namespace
}  // namespace fgs::cli
