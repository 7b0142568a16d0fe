#pragma once
// Small problem builders shared by the fem tests.
#include <cmath>
#include <vector>

#include "fem/problem.hpp"

namespace fgs::fem::testing {

// A box of nx x ny x nz elements of edge h, uniform E and nu, nothing fixed, no load.
inline ElasticProblem box(int nx, int ny, int nz, double h, float e, float nu) {
  ElasticProblem p;
  p.grid = core::Grid3{nx, ny, nz, h, {0.0, 0.0, 0.0}};
  p.youngs_MPa.assign(p.grid.size(), e);
  p.poisson.assign(p.grid.size(), nu);
  p.fixed.assign(num_nodes(p.grid), 0);
  p.force_N.assign(3 * num_nodes(p.grid), 0.0);
  return p;
}

// Fixes component c on every node of the face x_d = 0 (side 0) or x_d = max (side 1).
inline void fix_face(ElasticProblem& p, int d, int side, std::uint8_t mask) {
  const int n[3] = {p.grid.nx, p.grid.ny, p.grid.nz};
  for (int k = 0; k <= n[2]; ++k)
    for (int j = 0; j <= n[1]; ++j)
      for (int i = 0; i <= n[0]; ++i) {
        const int c[3] = {i, j, k};
        if (c[d] == side * n[d]) p.fixed[node_index(p.grid, i, j, k)] |= mask;
      }
}

// Consistent nodal forces of a uniform traction t [MPa] in direction comp on face x_d = max.
inline void traction_on_max_face(ElasticProblem& p, int d, int comp, double t) {
  const int n[3] = {p.grid.nx, p.grid.ny, p.grid.nz};
  const int a = (d + 1) % 3, b = (d + 2) % 3;
  const double q = 0.25 * t * p.grid.h * p.grid.h;
  for (int eb = 0; eb < n[b]; ++eb)
    for (int ea = 0; ea < n[a]; ++ea)
      for (int sb = 0; sb <= 1; ++sb)
        for (int sa = 0; sa <= 1; ++sa) {
          int c[3];
          c[d] = n[d], c[a] = ea + sa, c[b] = eb + sb;
          p.force_N[3 * node_index(p.grid, c[0], c[1], c[2]) + std::size_t(comp)] += q;
        }
}

// Node coordinates [mm].
inline std::array<double, 3> node_xyz(const ElasticProblem& p, std::size_t n) {
  const std::size_t nx1 = std::size_t(p.grid.nx) + 1, ny1 = std::size_t(p.grid.ny) + 1;
  const double i = double(n % nx1), j = double((n / nx1) % ny1), k = double(n / (nx1 * ny1));
  return {p.grid.origin[0] + i * p.grid.h, p.grid.origin[1] + j * p.grid.h, p.grid.origin[2] + k * p.grid.h};
}

// Checkerboard of 4-element cubes, stiff (e_hi) and soft (e_lo), all fixed at z = 0, shear + compression
// load on the top face.
inline ElasticProblem checker(int n, float e_hi, float e_lo) {
  ElasticProblem p = box(n, n, n, 1.0 / n, e_lo, 0.3f);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        if ((i / 4 + j / 4 + k / 4) % 2 == 0) p.youngs_MPa[p.grid.index(i, j, k)] = e_hi;
  fix_face(p, 2, 0, 7);
  traction_on_max_face(p, 2, 0, 1.0);
  traction_on_max_face(p, 2, 2, -1.0);
  return p;
}

inline double norm(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x * x;
  return std::sqrt(s);
}

}  // namespace fgs::fem::testing
