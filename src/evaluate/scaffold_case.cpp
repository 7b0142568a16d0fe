#include "evaluate/scaffold_case.hpp"

#include "core/error.hpp"
#include "geometry/lattice.hpp"

namespace fgs::evaluate {

porosity::ClosureOptions case_closure_options(const defect::DefectSpec& defect) {
  porosity::ClosureOptions o;
  o.voxel_mm = defect.mesh.lattice_mm;
  return o;
}

ScaffoldCase build_case(const geometry::Design& design, const defect::DefectSpec& defect) {
  const auto invalid = geometry::validate(design);
  if (!invalid.ok()) throw core::InputError("design", invalid.key, "", invalid.rule);
  return build_case(porosity::close(design, case_closure_options(defect)), defect);
}

ScaffoldCase build_case(const porosity::ClosureResult& closure, const defect::DefectSpec& defect) {
  ScaffoldCase c;
  c.closure = closure;
  const geometry::Design& design = closure.design;
  if (c.closure.status != core::SolveStatus::kConverged) {
    c.infeasible_reason = c.closure.status == core::SolveStatus::kInfeasible
                              ? c.closure.infeasible_key + ": " + c.closure.infeasible_rule
                              : "porosity closure did not converge";
    return c;
  }
  const geometry::SolvedDesign& solved = c.closure.solved;
  // The scaffold envelope comes from the design; the defect file only says where it sits.
  defect::DefectSpec placed = defect;
  placed.scaffold_diameter_mm = design.envelope.diameter_mm;
  placed.scaffold_height_mm = design.envelope.height_mm;
  c.model = defect::build_defect(placed, [&](const core::Grid3& g, std::span<std::uint8_t> labels) {
    geometry::voxelize(solved, g, labels);
  });
  const auto counts = c.model.label_counts();
  const double pore = double(counts[std::size_t(core::Label::kPore)]);
  const double solid = double(counts[std::size_t(core::Label::kScaffold)]);
  c.voxel_porosity = pore + solid > 0 ? pore / (pore + solid) : 0.0;
  c.feasible = true;
  return c;
}

}  // namespace fgs::evaluate
