#include "fem/fields.hpp"

#include <cmath>
#include <stdexcept>

#include "fem/hex8.hpp"

namespace fgs::fem {

std::array<double, 6> element_centre_strain(const ElasticProblem& pb, const std::vector<double>& u, int i, int j,
                                            int k) {
  // At the centre every dN_a/dx_c = +-1/(4h): strain components are signed sums of nodal values.
  const hex8::Gradients g = hex8::centre_gradients(pb.grid.h);
  double du[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};  // du[c][d] = d u_c / d x_d
  for (int a = 0; a < hex8::kNodes; ++a) {
    const auto o = hex8::corner(a);
    const std::size_t n = node_index(pb.grid, i + o[0], j + o[1], k + o[2]);
    for (int c = 0; c < 3; ++c)
      for (int d = 0; d < 3; ++d) du[c][d] += u[3 * n + std::size_t(c)] * g(d, a);
  }
  return {du[0][0], du[1][1], du[2][2], du[1][2] + du[2][1], du[0][2] + du[2][0], du[0][1] + du[1][0]};
}

double von_mises(const std::array<double, 6>& s) {
  const double a = s[0] - s[1], b = s[1] - s[2], c = s[2] - s[0];
  return std::sqrt(0.5 * (a * a + b * b + c * c) + 3.0 * (s[3] * s[3] + s[4] * s[4] + s[5] * s[5]));
}

double octahedral_shear_strain(const std::array<double, 6>& e, ShearStrainDefinition def) {
  const double f = def == ShearStrainDefinition::kTensor ? 0.5 : 1.0;  // tensor shear = gamma / 2
  const double a = e[0] - e[1], b = e[1] - e[2], c = e[2] - e[0];
  const double syz = f * e[3], sxz = f * e[4], sxy = f * e[5];
  return (2.0 / 3.0) * std::sqrt(a * a + b * b + c * c + 6.0 * (syz * syz + sxz * sxz + sxy * sxy));
}

ElementFields element_fields(const ElasticProblem& pb, const std::vector<double>& u, ShearStrainDefinition def) {
  if (u.size() != 3 * num_nodes(pb.grid))
    throw std::invalid_argument("element_fields: u must have 3 x num_nodes entries");
  const auto& g = pb.grid;
  ElementFields f;
  f.von_mises_MPa.assign(g.size(), 0.0f);
  f.octahedral_shear_strain.assign(g.size(), 0.0f);
  f.volumetric_strain.assign(g.size(), 0.0f);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t e = g.index(i, j, k);
        const double E = pb.youngs_MPa[e];
        if (!(E > 0.0)) continue;
        const auto eps = element_centre_strain(pb, u, i, j, k);
        const double lam = hex8::lame_lambda(E, pb.poisson[e]), mu = hex8::lame_mu(E, pb.poisson[e]);
        const double tr = eps[0] + eps[1] + eps[2];
        const std::array<double, 6> s{lam * tr + 2 * mu * eps[0], lam * tr + 2 * mu * eps[1],
                                      lam * tr + 2 * mu * eps[2], mu * eps[3], mu * eps[4], mu * eps[5]};
        f.von_mises_MPa[e] = float(von_mises(s));
        f.octahedral_shear_strain[e] = float(octahedral_shear_strain(eps, def));
        f.volumetric_strain[e] = float(tr);
      }
  return f;
}

}  // namespace fgs::fem
