#pragma once
/// The voxel finite-element problem as data: the contract between the defect model (which builds it),
/// the evaluator (which updates element properties) and the solvers in this module.
///
/// Elements are the cells of `grid` (trilinear hexahedra, edge grid.h [mm]); nodes are the cell corners,
/// (nx+1)*(ny+1)*(nz+1) of them, x fastest: node(i,j,k) = i + (nx+1)*(j + (ny+1)*k), 0 <= i <= nx.
/// Per-element arrays have grid.size() entries; per-node vector arrays have 3*num_nodes entries,
/// component fastest (u_x, u_y, u_z of node 0, then node 1, ...).
#include <cstdint>
#include <vector>

#include "core/grid.hpp"

namespace fgs::fem {

/// Number of nodes of an element grid.
inline std::size_t num_nodes(const core::Grid3& g) {
  return std::size_t(g.nx + 1) * std::size_t(g.ny + 1) * std::size_t(g.nz + 1);
}
/// Flat node index of corner (i,j,k).
inline std::size_t node_index(const core::Grid3& g, int i, int j, int k) {
  return std::size_t(i) + std::size_t(g.nx + 1) * (std::size_t(j) + std::size_t(g.ny + 1) * std::size_t(k));
}

/// Linear elastic voxel problem. Elements with youngs_MPa == 0 are void (not in the model); nodes that
/// touch no active element are eliminated by the solver.
struct ElasticProblem {
  core::Grid3 grid;                 ///< element grid [mm]
  std::vector<float> youngs_MPa;    ///< per element, >= 0 (0 = void)
  std::vector<float> poisson;       ///< per element, in [0, 0.5)
  std::vector<std::uint8_t> fixed;  ///< per node: bit c set = displacement component c fixed to 0
  std::vector<double> force_N;      ///< per node x 3: applied nodal forces [N]
};

/// Poroelastic (Biot) extension: per-element fluid properties and per-node drainage.
struct PoroelasticProblem {
  ElasticProblem solid;                        ///< drained skeleton, loads and displacement fixities
  std::vector<float> permeability_mm4_per_Ns;  ///< per element, k/mu [mm^4/(N s)]; 0 = impermeable
  std::vector<float> biot_alpha;               ///< per element, Biot coefficient in [0, 1]
  std::vector<float> storage_per_MPa;          ///< per element, 1/M [1/MPa]
  std::vector<float> porosity;                 ///< per element, void fraction (for seepage velocity)
  std::vector<std::uint8_t> drained;           ///< per node: 1 = pore pressure fixed to 0
  double ramp_time_s = 1.0;                    ///< load ramped linearly from 0 over this time
  int time_steps = 4;                          ///< backward-Euler steps over the ramp
};

}  // namespace fgs::fem
