// fgscaffold generate <design.toml>: close the porosity, voxelise, write STL, .vti and pictures.
//
//   fgscaffold generate designs/axial_type2.toml                 -> results/axial_type2-generate/
//   fgscaffold generate designs/radial_type1.toml --voxel-mm 0.2 --no-stl
//
// Steps: 1 read the design (strict), 2 Ceres porosity closure, 3 voxelise at --voxel-mm,
// 4 watertight STL from the voxels, 5 .vti label image, 6 PNG sections and pore-size profiles,
// 7 summary.json + manifest.json, committed atomically. Bad input or an infeasible design: one error,
// exit 2, nothing written.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

#include "cli/command.hpp"
#include "cli/option_checks.hpp"
#include "core/error.hpp"
#include "core/violation.hpp"
#include "core/memory.hpp"
#include "evaluate/preflight.hpp"
#include "geometry/lattice.hpp"
#include "geometry/voxel_mesh.hpp"
#include "io/design_io.hpp"
#include "io/report.hpp"
#include "io/run_folder.hpp"
#include "io/stl.hpp"
#include "io/strict_toml.hpp"
#include "io/vti.hpp"
#include "plot/line_plot.hpp"
#include "plot/map.hpp"
#include "porosity/closure.hpp"

namespace fgs::cli {
namespace {

struct GenerateOptions {
  double voxel_mm = 0.1;
  double stl_voxel_mm = 0.0;  // 0: same as voxel_mm
  bool no_stl = false;
  bool no_vti = false;
  const CLI::Option* stl_voxel_option = nullptr;  // to tell an explicit --stl-voxel-mm from the default
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Section of a label grid as category codes (row 0 at the top): plane "xz" at j, or "xy" at k.
std::vector<std::uint8_t> section(const core::Grid3& g, const std::vector<std::uint8_t>& labels, bool xz,
                                  int index, int* w, int* h) {
  std::vector<std::uint8_t> codes;
  if (xz) {
    *w = g.nx;
    *h = g.nz;
    codes.resize(std::size_t(g.nx) * g.nz);
    for (int row = 0; row < g.nz; ++row)
      for (int i = 0; i < g.nx; ++i) codes[std::size_t(row) * g.nx + i] = labels[g.index(i, index, g.nz - 1 - row)];
  } else {
    *w = g.nx;
    *h = g.ny;
    codes.resize(std::size_t(g.nx) * g.ny);
    for (int row = 0; row < g.ny; ++row)
      for (int i = 0; i < g.nx; ++i) codes[std::size_t(row) * g.nx + i] = labels[g.index(i, g.ny - 1 - row, index)];
  }
  return codes;
}

int run_generate(const CommonOptions& common, const GenerateOptions& opt) {
  const auto t_start = std::chrono::steady_clock::now();
  // 1. Inputs.
  // The voxel edges' one range (the flags check their type only).
  constexpr double kMinVoxel = 0.005, kMaxVoxel = 5.0;
  const std::string voxel_rule = core::in_range_rule(kMinVoxel, kMaxVoxel);
  if (!(opt.voxel_mm >= kMinVoxel && opt.voxel_mm <= kMaxVoxel))
    throw core::InputError("", "--voxel-mm", io::format_number(opt.voxel_mm), voxel_rule);
  const double stl_h = opt.stl_voxel_mm != 0.0 ? opt.stl_voxel_mm : opt.voxel_mm;  // 0: --voxel-mm
  if (!(stl_h >= kMinVoxel && stl_h <= kMaxVoxel))
    throw core::InputError("", "--stl-voxel-mm", io::format_number(opt.stl_voxel_mm), voxel_rule);
  if (opt.no_stl && opt.stl_voxel_option && opt.stl_voxel_option->count() > 0)
    throw core::InputError("", "--stl-voxel-mm", io::format_number(opt.stl_voxel_mm),
                           "conflicts with --no-stl (no STL is written)");
  const geometry::Design design = io::load_design(common.input);
  evaluate::check_memory(evaluate::estimate_generate(design, opt.voxel_mm, opt.no_stl ? 0.0 : stl_h),
                         core::memory_limit_bytes(), {common.input, "", ""});
  const io::RunLock lock(common.run_dir());
  progress(common, "generate " + design.name + ": closing porosity");

  // 2. Closure.
  auto t0 = std::chrono::steady_clock::now();
  porosity::ClosureOptions copt;
  copt.voxel_mm = opt.voxel_mm;  // voxel check at the output resolution
  porosity::ClosureResult closure = porosity::close(design, copt);
  const double t_closure = seconds_since(t0);
  if (closure.status == core::SolveStatus::kInfeasible)
    throw core::InputError(common.input, closure.infeasible_key, "", "design infeasible: " + closure.infeasible_rule);
  if (closure.status != core::SolveStatus::kConverged)
    throw std::runtime_error("porosity closure did not converge (model porosity " +
                             io::format_number(closure.model_porosity) + "): " + closure.ceres_summary);
  const geometry::SolvedDesign& solved = closure.solved;

  // 3. Voxels (made by the closure's voxel check; timed again here for the report).
  progress(common, "generate " + design.name + ": voxelising");
  t0 = std::chrono::steady_clock::now();
  const core::Grid3 grid = closure.voxel_grid;
  std::vector<std::uint8_t> labels(grid.size(), std::uint8_t(core::Label::kVoid));
  geometry::voxelize(solved, grid, labels);
  const double t_voxel = seconds_since(t0);
  if (labels != closure.voxel_labels) throw std::logic_error("voxelisation is not reproducible");
  std::vector<std::uint8_t>().swap(closure.voxel_labels);
  const auto counts = geometry::count_labels(labels);
  const double voxel_porosity = counts.porosity();
  const double error_pp = 100.0 * (voxel_porosity - closure.target_porosity);
  const auto ext = geometry::extremes(solved);

  io::RunFolder run(common.run_dir());
  nlohmann::json files = nlohmann::json::array();
  auto write = [&](const std::string& name, const std::string& bytes) {
    run.write(name, bytes);
    files.push_back(name);
  };

  // 4. STL.
  nlohmann::json stl_json = nullptr;
  double t_stl = 0.0;
  if (!opt.no_stl) {
    progress(common, "generate " + design.name + ": meshing STL");
    t0 = std::chrono::steady_clock::now();
    core::Grid3 sg = grid;
    std::vector<std::uint8_t> coarse;
    const std::vector<std::uint8_t>* src = &labels;
    if (std::abs(stl_h - opt.voxel_mm) > 1e-12) {
      sg = geometry::scaffold_grid(solved, stl_h);
      coarse.assign(sg.size(), std::uint8_t(core::Label::kVoid));
      geometry::voxelize(solved, sg, coarse);
      src = &coarse;
    }
    const auto mesh = geometry::mesh_voxels(sg, *src, std::uint8_t(core::Label::kScaffold));
    write(design.name + ".stl", io::encode_stl(mesh, "fgscaffold " + design.name + " (mm)"));
    t_stl = seconds_since(t0);
    stl_json = {{"file", design.name + ".stl"},
                {"voxel_mm", stl_h},
                {"triangles", mesh.triangles.size()},
                {"filled_voxels", mesh.filled_voxels},
                {"volume_mm3", mesh.volume_mm3()},
                {"scaffold_voxel_volume_mm3", double(mesh.solid_voxels - mesh.filled_voxels) * sg.cell_volume()}};
  }

  // 5. Label image.
  if (!opt.no_vti) write(design.name + ".vti", io::encode_vti(grid, {io::VtiField{"label", &labels, 1}}));

  // 6. Pictures: x-z mid-plane, top and mid-height x-y sections, pore-size profiles.
  const std::vector<plot::Rgb> palette = {{255, 255, 255}, {214, 228, 240}, {30, 30, 30}};
  const std::vector<std::string> legend = {"", "pore", "scaffold"};
  int w = 0, h = 0;
  auto codes = section(grid, labels, true, grid.ny / 2, &w, &h);
  write("section_xz_mid.png", plot::category_map(codes, w, h, palette, legend,
                                                 {design.name + ": x-z mid-plane", 2, grid.h, "+x right, +z up"},
                                                 plot::Format::kPng));
  codes = section(grid, labels, false, grid.nz - 1, &w, &h);
  write("section_xy_top.png", plot::category_map(codes, w, h, palette, legend,
                                                 {design.name + ": top x-y section", 2, grid.h, "+x right, +y up"},
                                                 plot::Format::kPng));
  codes = section(grid, labels, false, grid.nz / 2, &w, &h);
  write("section_xy_mid.png",
        plot::category_map(codes, w, h, palette, legend,
                           {design.name + ": mid-height x-y section", 2, grid.h, "+x right, +y up"},
                           plot::Format::kPng));
  {
    const double R = 0.5 * design.envelope.diameter_mm, Ri = 0.5 * design.envelope.inner_diameter_mm;
    const double H = design.envelope.height_mm;
    const plot::Rgb colours[3] = {{31, 119, 180}, {214, 39, 40}, {44, 160, 44}};
    std::vector<plot::Series> along_z, along_r;
    const double rs[3] = {Ri, 0.5 * (Ri + R), R};
    const double zs[3] = {0.0, 0.25 * H, 0.5 * H};
    for (int c = 0; c < 3; ++c) {
      plot::Series sz, sr;
      std::ostringstream lz, lr;
      lz << "r = " << rs[c] << " mm";
      lr << "z = " << zs[c] << " mm";
      sz.label = lz.str();
      sr.label = lr.str();
      sz.colour = sr.colour = colours[c];
      for (int i = 0; i <= 300; ++i) {
        const double z = H * i / 300.0, r = Ri + (R - Ri) * i / 300.0;
        sz.x.push_back(z);
        sz.y.push_back(geometry::pore_size(solved.design, rs[c], z));
        sr.x.push_back(r);
        sr.y.push_back(geometry::pore_size(solved.design, r, zs[c]));
      }
      along_z.push_back(sz);
      along_r.push_back(sr);
    }
    plot::PlotSpec spec;
    spec.title = design.name + ": pore size along the axis";
    spec.x_label = "z [mm]";
    spec.y_label = "pore size [mm]";
    spec.y_min = 0.0;
    for (plot::Format f : {plot::Format::kPng, plot::Format::kSvg, plot::Format::kPdf})
      write(std::string("profile_z.") + plot::extension(f), plot::line_plot(along_z, spec, f));
    spec.title = design.name + ": pore size along the radius";
    spec.x_label = "r [mm]";
    for (plot::Format f : {plot::Format::kPng, plot::Format::kSvg, plot::Format::kPdf})
      write(std::string("profile_r.") + plot::extension(f), plot::line_plot(along_r, spec, f));
  }

  // 7. Solved design, summary, manifest.
  write("design.toml", io::design_to_toml(closure.design));
  nlohmann::json summary;
  summary["design"] = design.name;
  summary["status"] = core::to_string(closure.status);
  summary["closure"] = {{"variable", geometry::to_string(design.closure.variable)},
                        {"initial_value", closure.initial_value},
                        {"value", closure.value},
                        {"feasible_interval", {closure.lower_bound, closure.upper_bound}},
                        {"target_porosity", closure.target_porosity},
                        {"model_target", closure.model_target},
                        {"model_offset", closure.design.closure.model_offset},
                        {"model_porosity", closure.model_porosity},
                        {"voxel_corrections", closure.voxel_corrections},
                        {"iterations", closure.iterations},
                        {"ceres", closure.ceres_summary}};
  summary["voxels"] = {{"voxel_mm", grid.h},
                       {"grid", {grid.nx, grid.ny, grid.nz}},
                       {"scaffold", counts.scaffold},
                       {"pore", counts.pore},
                       {"envelope", counts.scaffold + counts.pore},
                       {"porosity", voxel_porosity},
                       {"porosity_error_pp", error_pp},
                       {"within_0_5_pp", std::abs(error_pp) <= 0.5},
                       {"label_bytes", labels.size()}};
  summary["lattice"] = {{"type", geometry::to_string(design.lattice.type)},
                        {"grading", geometry::to_string(design.lattice.grading)},
                        {"min_pore_mm", ext.min_pore_mm},
                        {"max_pore_mm", ext.max_pore_mm},
                        {"min_strut_mm", ext.min_strut_mm},
                        {"max_strut_mm", ext.max_strut_mm},
                        {"min_cell_mm", ext.min_cell_mm},
                        {"max_cell_mm", ext.max_cell_mm},
                        {"unit_cells", ext.cell_count}};
  summary["stl"] = stl_json;
  summary["units"] = {{"length", "mm"}, {"volume", "mm^3"}, {"porosity", "void fraction"}, {"time", "s"}};
  summary["timings_s"] = {{"closure", t_closure}, {"voxelise", t_voxel}, {"stl", t_stl},
                          {"total", seconds_since(t_start)}};
  run.write_json("summary.json", summary);
  files.push_back("summary.json");
  nlohmann::json inputs = {{"design_file", common.input},
                           {"design", nlohmann::json::parse("null")},
                           {"voxel_mm", opt.voxel_mm},
                           {"stl_voxel_mm", opt.no_stl ? 0.0 : stl_h}};
  inputs["design"] = io::design_to_toml(design);
  run.write_manifest("generate", inputs, {{"seed", common.seed}, {"files", files}});
  if (const std::string e = io::write_report_or_error(run.staging_dir()); !e.empty())
    std::fprintf(stderr, "warning: %s\n", e.c_str());
  run.commit();
  std::ostringstream line;
  line.precision(4);
  line << "generate " << design.name << ": " << geometry::to_string(design.closure.variable) << " = "
       << closure.value << ", porosity model " << closure.model_porosity << " voxel " << voxel_porosity
       << " (" << seconds_since(t_start) << " s) -> " << run.final_dir().string();
  progress(common, line.str(), true);
  return 0;
}

const bool registered = register_command(Command{
    "generate", "solve the porosity closure, voxelise, write STL, .vti and pictures",
    [](CLI::App& app) -> Runner {
      auto opt = std::make_shared<GenerateOptions>();
      app.add_option("--voxel-mm", opt->voxel_mm, "voxel edge [mm] (default 0.1)")
          ->check(finite_number("--voxel-mm"));
      opt->stl_voxel_option = app.add_option("--stl-voxel-mm", opt->stl_voxel_mm,
                                             "voxel edge of the STL [mm] (default: --voxel-mm)")
                                  ->check(finite_number("--stl-voxel-mm"));
      app.add_flag("--no-stl", opt->no_stl, "do not write the STL");
      app.add_flag("--no-vti", opt->no_vti, "do not write the .vti label image");
      return [opt](const CommonOptions& common) { return run_generate(common, *opt); };
    }});

}  // namespace
}  // namespace fgs::cli
