// fgscaffold stress <design.toml>: the scaffold's von Mises stress in the plated defect under gait load.
//
//   fgscaffold stress designs/radial_type1.toml
//   fgscaffold stress designs/axial_uniform.toml --element-mm 0.4 --defect designs/defects/ovine_femur_30mm.toml
//
// Steps: 1 read design and defect (strict), 2 porosity closure, 3 defect lattice with the scaffold in it,
// 4 day-0 element properties (rule of mixtures), 5 elastic solve (multigrid PCG), 6 stress report (peak,
// 99th / 99.9th volume percentiles, peak location and quadrant), 7 stress.json, x–z / y–z maps, .vti.
#include <cmath>
#include <cstdio>
#include <memory>

#include "cli/command.hpp"
#include "cli/fe_resolution.hpp"
#include "cli/option_checks.hpp"
#include "core/memory.hpp"
#include "evaluate/preflight.hpp"
#include "cli/section_maps.hpp"
#include "core/error.hpp"
#include "evaluate/scaffold_case.hpp"
#include "evaluate/stress_analysis.hpp"
#include "io/defect_io.hpp"
#include "io/design_io.hpp"
#include "io/report.hpp"
#include "io/run_folder.hpp"
#include "io/strict_toml.hpp"
#include "io/vti.hpp"
#include "plot/map.hpp"

namespace fgs::cli {
namespace {

struct StressOptions {
  std::string defect = kDefaultDefect;
  double element_mm = 0.0;  // 0: the defect file's mesh.fe_factor
  double tolerance = 1e-8;
  bool jacobi = false;
  bool no_vti = false;
  double colour_max_MPa = 0.0;  // top of the maps' colour bar; 0: the design's peak
};

nlohmann::json report_json(const defect::StressReport& r) {
  return {{"max_MPa", r.max_MPa},
          {"p99_MPa", r.p99_MPa},
          {"p999_MPa", r.p999_MPa},
          {"peak_mm", r.peak_mm},
          {"peak_quadrant", r.quadrant},
          {"scaffold_elements", r.scaffold_elements},
          {"scaffold_volume_mm3", r.scaffold_volume_mm3}};
}

int run_stress(const CommonOptions& common, const StressOptions& opt) {
  // 1. Inputs.
  fem::SolverOptions solver;
  solver.relative_tolerance = opt.tolerance;
  solver.threads = common.threads;
  if (opt.jacobi) solver.preconditioner = fem::Preconditioner::kJacobi;
  throw_as_flag(solver.validate(), {{"relative_tolerance", "--tolerance"}});  // the solver owns its rule
  const geometry::Design design = io::load_design(common.input);
  const defect::DefectSpec spec = io::load_defect(opt.defect);
  const int k = fe_factor_for(spec, opt.element_mm);
  if (opt.colour_max_MPa < 0)
    throw core::InputError("", "--colour-max-MPa", io::format_number(opt.colour_max_MPa),
                           "must be >= 0 (0: the design's peak)");
  const evaluate::InputFiles files{common.input, opt.defect, ""};
  evaluate::check_design_fits_defect(design, spec, files);
  evaluate::check_memory(evaluate::estimate_stress(design, spec, k), core::memory_limit_bytes(), files);
  const io::RunLock lock(common.run_dir());

  // 2–3. Closure and defect lattice.
  progress(common, "stress " + design.name + ": porosity closure and defect lattice");
  evaluate::ScaffoldCase c = evaluate::build_case(design, spec);
  if (!c.feasible) throw core::InputError(common.input, "", "", "design infeasible: " + c.infeasible_reason);

  // 4–6. Properties, solve, report.
  progress(common, "stress " + design.name + ": elastic solve at " +
                       io::format_number(k * spec.mesh.lattice_mm) + " mm elements");
  const auto props = evaluate::day0_properties(c.model, k);
  const evaluate::StressAnalysis a = evaluate::analyse_stress(c.model, props, k, solver);
  if (a.solution.status != core::SolveStatus::kConverged)
    throw std::runtime_error("elastic solve did not converge: relative residual " +
                             io::format_number(a.solution.relative_residual) + " after " +
                             std::to_string(a.solution.iterations) + " iterations");
  progress(common, "stress " + design.name + ": peak " + io::format_number(std::round(a.report.max_MPa * 10) / 10) +
                       " MPa, p99 " + io::format_number(std::round(a.report.p99_MPa * 10) / 10) + " MPa",
           true);

  // 7. Outputs.
  io::RunFolder run(common.run_dir());
  const core::Grid3& g = a.problem.grid;
  const auto& box = c.model.scaffold_box;
  const int i0 = box.lo[0] / k, i1 = (box.hi[0] + k - 1) / k;
  const int j0 = box.lo[1] / k, j1 = (box.hi[1] + k - 1) / k;
  const int k0 = box.lo[2] / k, k1 = (box.hi[2] + k - 1) / k;
  const int jmid = cell_at(g, 1, c.model.scaffold_origin_mm[1] + 0.5 * g.h);
  const int imid = cell_at(g, 0, c.model.scaffold_origin_mm[0] + 0.5 * g.h);
  // A fixed top (--colour-max-MPa) makes maps of several designs comparable; values above it saturate.
  const double vmax = opt.colour_max_MPa > 0 ? opt.colour_max_MPa : a.report.max_MPa > 0 ? a.report.max_MPa : 1.0;
  const int ppc = std::max(2, 600 / std::max(1, k1 - k0));
  const Section xz = mid_section(g, a.scaffold_von_mises_MPa, a.scaffold_fraction, false, jmid, i0, i1, k0, k1);
  const Section yz = mid_section(g, a.scaffold_von_mises_MPa, a.scaffold_fraction, true, imid, j0, j1, k0, k1);
  run.write("stress_xz.png", plot::scalar_map(xz.values, xz.w, xz.h, 0.0, vmax, "von Mises [MPa]",
                                              {design.name + ": scaffold von Mises, x-z mid-plane", ppc,
                                               xz.cell_mm, "+x right (lateral), proximal up"},
                                              plot::Format::kPng, &xz.mask));
  run.write("stress_yz.png", plot::scalar_map(yz.values, yz.w, yz.h, 0.0, vmax, "von Mises [MPa]",
                                              {design.name + ": scaffold von Mises, y-z mid-plane", ppc,
                                               yz.cell_mm, "+y right (anterior), proximal up"},
                                              plot::Format::kPng, &yz.mask));
  if (!opt.no_vti) {
    run.write("fields.vti", io::encode_vti(g, {{"scaffold_fraction", &a.scaffold_fraction, 1},
                                               {"youngs_MPa", &a.problem.youngs_MPa, 1},
                                               {"von_mises_MPa", &a.element_von_mises_MPa, 1},
                                               {"scaffold_von_mises_MPa", &a.scaffold_von_mises_MPa, 1},
                                               {"octahedral_shear_strain", &a.octahedral_shear_strain, 1}}));
  }
  nlohmann::json out;
  out["design"] = design.name;
  out["defect"] = spec.name;
  out["units"] = {{"stress", "MPa"}, {"length", "mm"}};
  out["element_mm"] = k * spec.mesh.lattice_mm;
  out["lattice_mm"] = spec.mesh.lattice_mm;
  out["porosity"] = {{"target", c.closure.target_porosity},
                     {"model", c.closure.model_porosity},
                     {"voxel_in_defect", c.voxel_porosity}};
  out["scaffold_von_mises"] = report_json(a.report);
  out["scaffold_von_mises"]["definition"] = "D(E_Ti, nu_Ti) applied to the element centre strain";
  // Where along the scaffold the peak sits (the paper reports it by height): above its bottom face.
  out["scaffold_von_mises"]["peak_height_mm"] = a.report.peak_mm[2] - c.model.scaffold_origin_mm[2];
  out["maps_colour_max_MPa"] = vmax;
  out["element_von_mises"] = report_json(a.element_report);
  out["element_von_mises"]["definition"] = "rule-of-mixtures element stress D_mix eps";
  out["solver"] = {{"preconditioner", opt.jacobi ? "jacobi" : "multigrid"},
                   {"status", core::to_string(a.solution.status)},
                   {"iterations", a.solution.iterations},
                   {"relative_residual", a.solution.relative_residual},
                   {"free_dofs", a.solution.free_dofs},
                   {"levels", a.solution.levels},
                   {"setup_s", a.solution.setup_s},
                   {"solve_s", a.solution.solve_s},
                   {"memory_bytes", a.solution.memory_bytes}};
  out["load"] = {{"axial_N", spec.load.axial_N}, {"moment_Nmm", spec.load.moment_Nmm},
                 {"moment_axis", spec.load.moment_axis},
                 {"coupling", "distributing (linear traction on the proximal cortical end face)"}};
  run.write_json("stress.json", out);
  run.write_manifest("stress", {{"design", common.input}, {"defect", opt.defect},
                                {"element_mm", k * spec.mesh.lattice_mm}, {"threads", common.threads}});
  if (const std::string e = io::write_report_or_error(run.staging_dir()); !e.empty())
    std::fprintf(stderr, "warning: %s\n", e.c_str());
  run.commit();
  if (!common.quiet) std::printf("%s\n", run.final_dir().string().c_str());
  return 0;
}

const bool registered = register_command(
    {"stress", "von Mises stress of the scaffold in the plated defect",
     [](CLI::App& app) -> Runner {
       auto opt = std::make_shared<StressOptions>();
       app.add_option("--defect", opt->defect, "defect file")->capture_default_str();
       app.add_option("--element-mm", opt->element_mm, "FE element edge [mm] (default: the defect file's)")
           ->check(finite_number("--element-mm"));
       app.add_option("--tolerance", opt->tolerance, "PCG relative tolerance")
           ->check(finite_number("--tolerance"))->capture_default_str();
       app.add_flag("--jacobi", opt->jacobi, "Jacobi-PCG instead of multigrid (for comparison)");
       app.add_flag("--no-vti", opt->no_vti, "skip the .vti field file");
       app.add_option("--colour-max-MPa", opt->colour_max_MPa,
                      "top of the stress maps' colour bar [MPa] (0: the design's peak; a common value compares designs)")
           ->check(finite_number("--colour-max-MPa"))->capture_default_str();
       return [opt](const CommonOptions& common) { return run_stress(common, *opt); };
     }});

}  // namespace
}  // namespace fgs::cli
