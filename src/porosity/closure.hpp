#pragma once
/// The porosity closure: solve the design's free variable so that the smooth porosity model equals the
/// target, inside the minimum pore and strut limits (Ceres, automatic differentiation with Jets).
///
/// Model: porosity = 1 - (1 / V) * integral over the envelope of the local solid fraction f(r, z)
/// dV (dV = 2 pi r dr dz), with f from geometry::local_state (closed forms per lattice), integrated by
/// composite Gauss-Legendre quadrature in r and z (one dimension only when f depends on one).
#include <string>

#include "core/error.hpp"
#include "geometry/design.hpp"
#include "geometry/lattice.hpp"

namespace fgs::porosity {

/// Options of the closure (validated on entry; bad values throw std::invalid_argument).
struct ClosureOptions {
  int panels = 256;              ///< quadrature panels per direction (4 Gauss points each), >= 8
  double tolerance = 1e-4;       ///< required |model porosity - target|
  int max_iterations = 100;      ///< Ceres iterations, >= 1
  int bound_samples = 100;       ///< samples of the variable when locating the feasible interval
};

/// Outcome of a closure.
struct ClosureResult {
  core::SolveStatus status = core::SolveStatus::kNotConverged;
  geometry::Design design;         ///< the design with the closure variable at its solved value
  geometry::SolvedDesign solved;   ///< prepared field (valid when status is kConverged)
  double initial_value = 0.0;      ///< closure variable before solving
  double value = 0.0;              ///< closure variable after solving
  double lower_bound = 0.0, upper_bound = 0.0;  ///< feasible interval of the variable
  double model_porosity = 0.0;     ///< smooth-model porosity at `value`
  double target_porosity = 0.0;
  std::string ceres_summary;       ///< Ceres BriefReport (empty if Ceres was not run)
  int iterations = 0;
  /// Empty unless infeasible: the limiting rule, e.g. "closure.min_strut_mm: ...".
  std::string infeasible_key;
  std::string infeasible_rule;
};

/// Smooth-model porosity of a design as it stands (no solve).
double model_porosity(const geometry::Design& design, const ClosureOptions& options = {});

/// Solve the closure. The design must be valid (geometry::validate); never throws for infeasible
/// designs: they come back with status kInfeasible and the limiting rule.
ClosureResult close(const geometry::Design& design, const ClosureOptions& options = {});

}  // namespace fgs::porosity
