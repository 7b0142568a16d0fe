#include "evaluate/stress_analysis.hpp"

#include "fem/fields.hpp"

namespace fgs::evaluate {

defect::ElementProperties day0_properties(const defect::DefectModel& model, int fe_factor) {
  const auto table = defect::label_materials(model.spec.materials);
  return defect::block_average(model.lattice, model.labels, table, fe_factor);
}

std::vector<float> scaffold_von_mises(const fem::ElasticProblem& problem, const std::vector<double>& u,
                                      const defect::SiteMaterial& ti,
                                      const std::vector<float>& scaffold_fraction) {
  // Iso-strain within a mixed element: the titanium sees the element strain.
  const double lambda = ti.youngs_MPa * ti.poisson / ((1 + ti.poisson) * (1 - 2 * ti.poisson));
  const double mu = ti.youngs_MPa / (2 * (1 + ti.poisson));
  const core::Grid3& g = problem.grid;
  std::vector<float> out(g.size(), 0.0f);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t e = g.index(i, j, k);
        if (scaffold_fraction[e] <= 0.0f) continue;
        const auto eps = fem::element_centre_strain(problem, u, i, j, k);
        const double tr = eps[0] + eps[1] + eps[2];
        const std::array<double, 6> sigma{lambda * tr + 2 * mu * eps[0], lambda * tr + 2 * mu * eps[1],
                                          lambda * tr + 2 * mu * eps[2], mu * eps[3],
                                          mu * eps[4],                   mu * eps[5]};
        out[e] = float(fem::von_mises(sigma));
      }
  return out;
}

StressAnalysis analyse_stress(const defect::DefectModel& model, const defect::ElementProperties& props,
                              int fe_factor, const fem::SolverOptions& solver,
                              const std::vector<double>* initial_guess) {
  StressAnalysis a;
  a.problem = defect::make_elastic_problem(model, fe_factor, props);
  a.solution = fem::ElasticSolver(a.problem, solver).solve(initial_guess);
  const auto fields =
      fem::element_fields(a.problem, a.solution.displacement_mm, fem::ShearStrainDefinition::kTensor);
  a.element_von_mises_MPa = fields.von_mises_MPa;
  a.octahedral_shear_strain = fields.octahedral_shear_strain;
  a.scaffold_fraction = defect::label_fraction(model.lattice, model.labels, fe_factor,
                                               std::uint8_t(core::Label::kScaffold));

  a.scaffold_von_mises_MPa = scaffold_von_mises(a.problem, a.solution.displacement_mm,
                                                model.spec.materials.titanium, a.scaffold_fraction);
  a.report = defect::scaffold_stress_report(a.problem.grid, a.scaffold_von_mises_MPa, a.scaffold_fraction);
  a.element_report = defect::scaffold_stress_report(a.problem.grid, a.element_von_mises_MPa, a.scaffold_fraction);
  return a;
}

}  // namespace fgs::evaluate
