#pragma once
/// A design placed in a defect: the porosity closure solved and the plated-defect lattice built. The
/// first step of `stress` and `evaluate`.
#include <string>

#include "defect/defect_model.hpp"
#include "porosity/closure.hpp"

namespace fgs::evaluate {

struct ScaffoldCase {
  porosity::ClosureResult closure;  ///< the solved design (status kConverged when feasible)
  defect::DefectModel model;        ///< labelled lattice of the whole defect model (empty if infeasible)
  bool feasible = false;
  std::string infeasible_reason;    ///< "<key>: <rule>" when not feasible
  double voxel_porosity = 0;        ///< pore / (pore + scaffold) sites of the placed scaffold
};

/// The closure build_case(design, defect) runs: the owner's quadrature, with the voxel check at the
/// defect's lattice spacing so the placed scaffold meets the target.
porosity::ClosureOptions case_closure_options(const defect::DefectSpec& defect);

/// Close the design's porosity (case_closure_options) and build the case from that closure.
/// Throws core::InputError for an invalid design or defect; an infeasible closure returns
/// feasible = false (no lattice is built).
ScaffoldCase build_case(const geometry::Design& design, const defect::DefectSpec& defect);

/// Build the case from a closure already solved (a study's candidate is closed once, and the same
/// closure serves its cache key, its evaluations and its outputs). The design in `closure` must be
/// valid; an unconverged closure returns feasible = false with its reason.
ScaffoldCase build_case(const porosity::ClosureResult& closure, const defect::DefectSpec& defect);

}  // namespace fgs::evaluate
