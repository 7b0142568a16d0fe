#pragma once
/// A synthetic plated-bone-like voxel problem for solver tests and benchmarks (not the defect model of
/// src/defect): two cortical tubes (OD 21 / ID 15 mm, marrow inside) on both sides of a 30 mm defect
/// filled with a cubic titanium strut lattice in granulation tissue, a callus sleeve around it, a 316L
/// plate on the -x side joined to both tubes by four screws. Distal face (z = 0) fixed; proximal bone
/// face loaded by 1,372 N compression plus a 17,125 N mm bending moment (extra compression at +x).
/// Materials from the paper's Table 1 (titanium 104 GPa, steel 200 GPa, granulation 0.2 MPa): a 1e6
/// stiffness contrast. Element properties are sampled at element centres, so the plate-bone gap depends on
/// h (none at h = 1 mm, where they share nodes; one void layer at h = 0.5 mm).
#include <cmath>
#include <vector>

#include "fem/problem.hpp"

namespace fgs::fem::synthetic {

/// Options of the synthetic model; lengths in mm.
struct ModelOptions {
  double h = 0.5;              ///< element edge [mm]
  double defect_length = 30.0; ///< defect (scaffold) length along z [mm]
  double bone_length = 15.0;   ///< each cortical segment [mm]
  double cell = 2.0;           ///< lattice cell [mm]
  double strut = 1.0;          ///< square strut side [mm]
  double soft_MPa = 0.2;       ///< granulation tissue modulus [MPa]
  bool plate = true;           ///< include the plate and screws
};

/// Builds the problem; grid covers x in [-14, 12], y in [-12, 12], z in [0, 2 bone + defect].
inline ElasticProblem make_plated_bone(const ModelOptions& o = {}) {
  ElasticProblem p;
  const double zlen = 2 * o.bone_length + o.defect_length;
  p.grid.h = o.h;
  p.grid.origin = {-14.0, -12.0, 0.0};
  p.grid.nx = int(std::lround(26.0 / o.h));
  p.grid.ny = int(std::lround(24.0 / o.h));
  p.grid.nz = int(std::lround(zlen / o.h));
  const std::size_t ne = p.grid.size();
  p.youngs_MPa.assign(ne, 0.0f);
  p.poisson.assign(ne, 0.3f);
  const double z0 = o.bone_length, z1 = o.bone_length + o.defect_length;
  auto in_strut = [&](double v) { double m = std::fmod(v + 100.0 * o.cell, o.cell); return m < o.strut; };
  for (int k = 0; k < p.grid.nz; ++k)
    for (int j = 0; j < p.grid.ny; ++j)
      for (int i = 0; i < p.grid.nx; ++i) {
        const auto c = p.grid.center(i, j, k);
        const double x = c[0], y = c[1], z = c[2], r = std::hypot(x, y);
        float e = 0.0f, nu = 0.3f;
        const bool bone_z = z < z0 || z > z1;
        if (bone_z && r <= 10.5 && r >= 7.5) e = 17000.0f;          // cortical bone
        else if (bone_z && r < 7.5) e = 2.0f, nu = 0.167f;          // marrow
        else if (!bone_z && r <= 10.5) {                            // scaffold envelope
          const int n = in_strut(x) + in_strut(y) + in_strut(z);
          if (n >= 2) e = 104000.0f; else e = float(o.soft_MPa), nu = 0.167f;
        } else if (!bone_z && r <= 11.5) e = float(o.soft_MPa), nu = 0.167f;  // callus sleeve
        if (o.plate && x >= -13.5 && x <= -11.0 && std::abs(y) <= 5.0 && z >= 3.0 && z <= zlen - 3.0)
          e = 200000.0f, nu = 0.305f;                                // plate
        for (double zs : {6.0, 10.0, zlen - 10.0, zlen - 6.0})       // screws along x
          if (o.plate && x >= -13.5 && x <= 10.0 && std::hypot(y, z - zs) <= 1.75) e = 200000.0f, nu = 0.305f;
        p.youngs_MPa[p.grid.index(i, j, k)] = e;
        p.poisson[p.grid.index(i, j, k)] = nu;
      }
  const std::size_t nn = num_nodes(p.grid);
  p.fixed.assign(nn, 0);
  p.force_N.assign(3 * nn, 0.0);
  for (int j = 0; j <= p.grid.ny; ++j)
    for (int i = 0; i <= p.grid.nx; ++i) p.fixed[node_index(p.grid, i, j, 0)] = 7;
  // Proximal face: nodes of bone elements in the top layer.
  std::vector<std::size_t> nodes;
  std::vector<double> xs;
  const int kt = p.grid.nz;
  for (int j = 0; j <= p.grid.ny; ++j)
    for (int i = 0; i <= p.grid.nx; ++i) {
      bool on_bone = false;
      for (int dj = -1; dj <= 0; ++dj)
        for (int di = -1; di <= 0; ++di) {
          const int ei = i + di, ej = j + dj;
          if (ei < 0 || ej < 0 || ei >= p.grid.nx || ej >= p.grid.ny) continue;
          on_bone = on_bone || p.youngs_MPa[p.grid.index(ei, ej, kt - 1)] == 17000.0f;
        }
      if (on_bone) {
        nodes.push_back(node_index(p.grid, i, j, kt));
        xs.push_back(p.grid.origin[0] + i * o.h);
      }
    }
  double xm = 0.0, sxx = 0.0;
  for (double x : xs) xm += x / double(xs.size());
  for (double x : xs) sxx += (x - xm) * (x - xm);
  const double axial = 1372.0, moment = 17125.0;
  for (std::size_t q = 0; q < nodes.size(); ++q)
    p.force_N[3 * nodes[q] + 2] = -axial / double(nodes.size()) - moment * (xs[q] - xm) / sxx;
  return p;
}

}  // namespace fgs::fem::synthetic
