#pragma once
/// Day-0 (or any-day) elastic stress analysis of the scaffold in the defect model.
///
/// Scaffold stress in a mixed element: element properties are a Voigt (iso-strain) rule of mixtures,
/// so the titanium in an element carries sigma_Ti = D(E_Ti, nu_Ti) eps, with eps the element's centre
/// strain. That is the scaffold stress reported; the element's own (mixture) stress D_mix eps is kept
/// beside it. At fe_factor 1 the two coincide on pure scaffold elements.
#include <vector>

#include "defect/defect_model.hpp"
#include "defect/fe_problem.hpp"
#include "defect/materials.hpp"
#include "defect/stress_report.hpp"
#include "fem/elastic_solver.hpp"
#include "fem/problem.hpp"

namespace fgs::evaluate {

struct StressAnalysis {
  fem::ElasticProblem problem;               ///< the solved problem (element grid = lattice / factor)
  fem::ElasticSolution solution;             ///< displacements, iterations, timings
  std::vector<float> element_von_mises_MPa;  ///< per element: von Mises of D_mix eps
  std::vector<float> scaffold_von_mises_MPa; ///< per element: von Mises of D_Ti eps where scaffold, else 0
  std::vector<float> scaffold_fraction;      ///< per element: scaffold sites / k^3
  std::vector<float> octahedral_shear_strain;  ///< per element, tensor definition
  defect::StressReport report;               ///< over scaffold_von_mises_MPa, weighted by fraction
  defect::StressReport element_report;       ///< the same over element_von_mises_MPa
};

/// Solve the elastic problem of `model` with element properties `props` (grid lattice / fe_factor) and
/// report the scaffold's von Mises stress. `initial_guess` (3 per node) warm-starts the solver.
StressAnalysis analyse_stress(const defect::DefectModel& model, const defect::ElementProperties& props,
                              int fe_factor, const fem::SolverOptions& solver = {},
                              const std::vector<double>* initial_guess = nullptr);

/// Per element: von Mises [MPa] of D(titanium) applied to the element's centre strain where
/// scaffold_fraction > 0, else 0. u: 3 per node of problem.grid.
std::vector<float> scaffold_von_mises(const fem::ElasticProblem& problem, const std::vector<double>& u,
                                      const defect::SiteMaterial& titanium,
                                      const std::vector<float>& scaffold_fraction);

/// Element properties of the model at day 0 (tissue spaces granulation), by rule of mixtures.
defect::ElementProperties day0_properties(const defect::DefectModel& model, int fe_factor);

}  // namespace fgs::evaluate
