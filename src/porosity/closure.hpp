#pragma once
/// The porosity closure: solve the design's free variable so that the smooth porosity model equals the
/// target, inside the minimum pore and strut limits (Ceres, automatic differentiation with Jets).
///
/// Model: porosity = 1 - (1 / V) * integral over the envelope of the local solid fraction f(r, z)
/// dV (dV = 2 pi r dr dz), with f from geometry::local_state (closed forms per lattice), integrated by
/// composite Gauss-Legendre quadrature in r and z (one dimension only when f depends on one).
#include <cstdint>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "geometry/design.hpp"
#include "geometry/lattice.hpp"
#include "core/violation.hpp"

namespace fgs::porosity {

/// Options of the closure (close() refuses broken rules with std::invalid_argument).
struct ClosureOptions {
  int panels = 256;              ///< quadrature panels per direction (4 Gauss points each), [8, 4096]
  double tolerance = 1e-4;       ///< required |model porosity - target|
  int max_iterations = 100;      ///< Ceres iterations, >= 1
  int bound_samples = 100;       ///< samples of the variable when locating the feasible interval
  /// > 0: voxel check. After solving, voxelise the scaffold at this edge [mm]; while the voxelised
  /// porosity misses the target by more than voxel_tolerance, shift the model target by the miss
  /// (design.closure.model_offset) and solve again, at most voxel_iterations times, keeping the
  /// iterate closest to the target. The smooth model neglects where the discrete struts fall
  /// relative to the envelope and the voxel grid; with graded cell size whole strut layers enter or
  /// leave the envelope as the variable changes, so the voxel porosity jumps and may stay outside
  /// the tolerance (reported in voxel_porosity).
  double voxel_mm = 0.0;
  double voxel_tolerance = 0.0025;  ///< allowed |voxel porosity - target| (0.25 percentage points)
  int voxel_iterations = 4;
  /// The first rule broken, if any (keys: the member names).
  core::Violation validate() const;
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
  double model_target = 0.0;       ///< target of the smooth model: target + design.closure.model_offset
  double voxel_porosity = -1.0;    ///< voxelised porosity (voxel check only; -1 if not checked)
  int voxel_corrections = 0;       ///< voxel-check re-solves before the kept iterate
  core::Grid3 voxel_grid;          ///< voxel check: the grid (geometry::scaffold_grid) ...
  std::vector<std::uint8_t> voxel_labels;  ///< ... and its labels (voxel_grid.size(), x fastest)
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

/// A closure solved in another process, rebuilt without solving: `design` (valid, unsolved) with its
/// closure variable at `value` and its model offset at `model_offset` (the solved result's value and
/// design.closure.model_offset), prepared, status kConverged, with its model porosity. Equal inputs
/// give the solved result's design and prepared field bit for bit, which is all a case builder
/// reads; the feasible interval, the voxel check and the Ceres report are not redone (left unset).
ClosureResult rebuild_solved(const geometry::Design& design, double value, double model_offset,
                             const ClosureOptions& options = {});

}  // namespace fgs::porosity
