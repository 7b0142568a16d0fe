#include "defect/fe_problem.hpp"

#include <cmath>
#include <map>
#include <stdexcept>
#include <string>

#include "core/error.hpp"

namespace fgs::defect {

namespace {
void check_grid(const DefectModel& model, int f, const ElementProperties& props) {
  if (f < 1 || model.lattice.nx % f || model.lattice.ny % f || model.lattice.nz % f)
    throw std::invalid_argument("defect FE problem: fe_factor must divide the lattice dimensions");
  const core::Grid3 eg = model.lattice.coarsened(f);
  if (props.grid.nx != eg.nx || props.grid.ny != eg.ny || props.grid.nz != eg.nz ||
      std::abs(props.grid.h - eg.h) > 1e-12 * eg.h || props.youngs_MPa.size() != eg.size())
    throw std::invalid_argument("defect FE problem: element properties are not on the model's FE grid");
}
}  // namespace

FaceNodes proximal_face(const DefectModel& model, int f) {
  const core::Grid3& g = model.lattice;
  if (f < 1 || g.nx % f || g.ny % f || g.nz % f)
    throw std::invalid_argument("proximal_face: fe_factor must divide the lattice dimensions");
  const core::Grid3 eg = g.coarsened(f);
  const int k_site = model.proximal_end_k - 1;
  const int k_plane = (model.proximal_end_k + f - 1) / f;
  FaceNodes face;
  face.z_mm = eg.origin[2] + k_plane * eg.h;
  std::map<std::size_t, double> weight;  // ordered: deterministic node order
  const double a = g.h * g.h;
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      if (model.labels[g.index(i, j, k_site)] != static_cast<std::uint8_t>(core::Label::kCortical)) continue;
      const int ie = i / f, je = j / f;
      const double xi = ((i - ie * f) + 0.5) / f, eta = ((j - je * f) + 0.5) / f;  // in (0, 1)
      const double w[4] = {(1 - xi) * (1 - eta), xi * (1 - eta), (1 - xi) * eta, xi * eta};
      const int di[4] = {0, 1, 0, 1}, dj[4] = {0, 0, 1, 1};
      for (int c = 0; c < 4; ++c) weight[fem::node_index(eg, ie + di[c], je + dj[c], k_plane)] += a * w[c];
    }
  double sx = 0, sy = 0;
  const std::size_t row = std::size_t(eg.nx + 1);
  const std::size_t layer = row * std::size_t(eg.ny + 1);
  for (const auto& [n, w] : weight) {
    face.nodes.push_back(n);
    face.area_mm2.push_back(w);
    face.area_total_mm2 += w;
    const std::size_t in = n % layer;
    sx += w * (eg.origin[0] + double(in % row) * eg.h);
    sy += w * (eg.origin[1] + double(in / row) * eg.h);
  }
  if (face.area_total_mm2 > 0) face.centroid_mm = {sx / face.area_total_mm2, sy / face.area_total_mm2};
  return face;
}

std::vector<double> coupling_forces(const core::Grid3& eg, const FaceNodes& face, const LoadSpec& load) {
  std::vector<double> f(3 * fem::num_nodes(eg), 0.0);
  if (face.nodes.empty() || face.area_total_mm2 <= 0)
    throw std::invalid_argument("coupling_forces: the proximal face is empty");
  const std::size_t row = std::size_t(eg.nx + 1);
  const std::size_t layer = row * std::size_t(eg.ny + 1);
  std::vector<double> X(face.nodes.size()), Y(face.nodes.size());
  double ixx = 0, iyy = 0, ixy = 0;
  for (std::size_t q = 0; q < face.nodes.size(); ++q) {
    const std::size_t in = face.nodes[q] % layer;
    X[q] = eg.origin[0] + double(in % row) * eg.h - face.centroid_mm[0];
    Y[q] = eg.origin[1] + double(in / row) * eg.h - face.centroid_mm[1];
    const double w = face.area_mm2[q];
    ixx += w * X[q] * X[q];
    iyy += w * Y[q] * Y[q];
    ixy += w * X[q] * Y[q];
  }
  double mx = 0, my = 0;
  const double norm = std::hypot(load.moment_axis[0], load.moment_axis[1]);
  if (load.moment_Nmm != 0.0 && norm > 0) {
    mx = load.moment_Nmm * load.moment_axis[0] / norm;
    my = load.moment_Nmm * load.moment_axis[1] / norm;
  }
  // f_z = w (a + b X + c Y): sum f_z = a A = -F; M_x = sum Y f_z = b Ixy + c Iyy;
  // M_y = -sum X f_z = -(b Ixx + c Ixy).
  const double a = -load.axial_N / face.area_total_mm2;
  double b = 0.0, c = 0.0;
  if (mx != 0.0 || my != 0.0) {
    const double det = ixy * ixy - iyy * ixx;
    if (std::abs(det) <= 1e-14 * (ixx * iyy + 1e-300))
      throw std::invalid_argument("coupling_forces: the face cannot carry a bending moment (degenerate area)");
    b = (mx * ixy - iyy * (-my)) / det;
    c = (ixy * (-my) - ixx * mx) / det;
  }
  for (std::size_t q = 0; q < face.nodes.size(); ++q)
    f[3 * face.nodes[q] + 2] += face.area_mm2[q] * (a + b * X[q] + c * Y[q]);
  return f;
}

core::Violation CouplingOptions::validate() const {
  if (!(cap_length_mm > 0.0) || !std::isfinite(cap_length_mm))
    return core::broken("cap_length_mm", cap_length_mm, "must be > 0");
  if (!(cap_stiffness_factor >= 1.0) || !std::isfinite(cap_stiffness_factor))
    return core::broken("cap_stiffness_factor", cap_stiffness_factor, "must be >= 1");
  return {};
}

fem::ElasticProblem make_elastic_problem(const DefectModel& model, int f, const ElementProperties& props,
                                         const CouplingOptions& coupling) {
  core::throw_if_broken(coupling.validate(), "coupling");
  check_grid(model, f, props);
  fem::ElasticProblem p;
  p.grid = props.grid;
  p.youngs_MPa = props.youngs_MPa;
  p.poisson = props.poisson;
  const core::Grid3& eg = p.grid;
  if (coupling.kind == Coupling::kStiffCap) {
    // Element layers whose centre lies within cap_length_mm below the proximal face plane, proximal
    // segment only (never reaching into the defect).
    const int k_plane = (model.proximal_end_k + f - 1) / f;
    const double z_face = eg.origin[2] + k_plane * eg.h;
    const double z_defect = eg.origin[2] + model.defect_k1 * model.lattice.h;
    for (int k = 0; k < k_plane; ++k) {
      const double zc = eg.origin[2] + (k + 0.5) * eg.h;
      if (zc < z_face - coupling.cap_length_mm || zc <= z_defect) continue;
      for (int j = 0; j < eg.ny; ++j)
        for (int i = 0; i < eg.nx; ++i) p.youngs_MPa[eg.index(i, j, k)] *= float(coupling.cap_stiffness_factor);
    }
  }
  p.fixed.assign(fem::num_nodes(eg), 0);
  for (int j = 0; j <= eg.ny; ++j)
    for (int i = 0; i <= eg.nx; ++i) p.fixed[fem::node_index(eg, i, j, 0)] = 0x7;
  p.force_N = coupling_forces(eg, proximal_face(model, f), model.spec.load);
  return p;
}

fem::PoroelasticProblem make_poroelastic_problem(const DefectModel& model, int f, const ElementProperties& props,
                                                 double ramp_time_s, int time_steps,
                                                 const CouplingOptions& coupling) {
  fem::PoroelasticProblem p;
  p.solid = make_elastic_problem(model, f, props, coupling);
  p.permeability_mm4_per_Ns = props.permeability_mm4_per_Ns;
  p.biot_alpha = props.biot_alpha;
  p.storage_per_MPa = props.storage_per_MPa;
  p.porosity = props.porosity;
  p.ramp_time_s = ramp_time_s;
  p.time_steps = time_steps;
  const core::Grid3& eg = p.solid.grid;
  // Bit 1: node of a permeable element; bit 2: node of a void element.
  std::vector<std::uint8_t> touch(fem::num_nodes(eg), 0);
  for (int k = 0; k < eg.nz; ++k)
    for (int j = 0; j < eg.ny; ++j)
      for (int i = 0; i < eg.nx; ++i) {
        const std::size_t e = eg.index(i, j, k);
        std::uint8_t bit = 0;
        if (props.youngs_MPa[e] <= 0.0f) bit = 2;
        else if (props.permeability_mm4_per_Ns[e] > 0.0f) bit = 1;
        if (!bit) continue;
        for (int c = 0; c < 8; ++c) touch[fem::node_index(eg, i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2))] |= bit;
      }
  p.drained.assign(touch.size(), 0);
  for (std::size_t n = 0; n < touch.size(); ++n) p.drained[n] = touch[n] == 3;
  return p;
}

}  // namespace fgs::defect
