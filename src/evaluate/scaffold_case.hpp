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

/// Close the design's porosity and build the defect lattice with the scaffold voxelised into it.
/// Throws core::InputError for an invalid design or defect; an infeasible closure returns
/// feasible = false (no lattice is built).
ScaffoldCase build_case(const geometry::Design& design, const defect::DefectSpec& defect);

}  // namespace fgs::evaluate
