#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "defect/fe_problem.hpp"
#include "defect_test_util.hpp"
#include "fem/elastic_solver.hpp"
#include "fem/fields.hpp"
#include "fem/poroelastic.hpp"

using fgs::core::Grid3;
using fgs::core::Label;
using namespace fgs::defect;

namespace {
struct Resultant {
  std::array<double, 3> force{0, 0, 0}, moment{0, 0, 0};
};
// Sum of nodal forces and their moment about (cx, cy, z of each node's plane).
Resultant resultant(const Grid3& eg, const std::vector<double>& f, double cx, double cy, double cz) {
  Resultant r;
  for (int k = 0; k <= eg.nz; ++k)
    for (int j = 0; j <= eg.ny; ++j)
      for (int i = 0; i <= eg.nx; ++i) {
        const std::size_t n = fgs::fem::node_index(eg, i, j, k);
        const double p[3] = {eg.origin[0] + i * eg.h - cx, eg.origin[1] + j * eg.h - cy, eg.origin[2] + k * eg.h - cz};
        const double* q = &f[3 * n];
        for (int c = 0; c < 3; ++c) r.force[c] += q[c];
        r.moment[0] += p[1] * q[2] - p[2] * q[1];
        r.moment[1] += p[2] * q[0] - p[0] * q[2];
        r.moment[2] += p[0] * q[1] - p[1] * q[0];
      }
  return r;
}

DefectModel coarse_model() { return build_defect(test::coarse_spec(0.5), test::disk_scaffold(10.5, 30.0)); }
}  // namespace

TEST(FeProblem, CouplingForcesAreStaticallyEquivalentToTheLoad) {
  const DefectModel m = coarse_model();
  for (int f : {1, 2, 4}) {
    const FaceNodes face = proximal_face(m, f);
    const Grid3 eg = m.lattice.coarsened(f);
    ASSERT_FALSE(face.nodes.empty());
    EXPECT_DOUBLE_EQ(face.z_mm, 70.0);
    // The cortical end face area against the annulus (stair-step only).
    const double annulus = 3.14159265358979 * (10.5 * 10.5 - 7.5 * 7.5);
    EXPECT_NEAR(face.area_total_mm2, annulus, 0.03 * annulus);
    EXPECT_NEAR(face.centroid_mm[0], 0.0, 0.05);
    for (const std::array<double, 3>& axis : {std::array<double, 3>{-1, 0, 0}, {0.6, -0.8, 0}, {1, 1, 0}}) {
      LoadSpec load{1372.0, 17125.0, axis};
      const auto forces = coupling_forces(eg, face, load);
      const Resultant r = resultant(eg, forces, face.centroid_mm[0], face.centroid_mm[1], face.z_mm);
      const double n = std::hypot(axis[0], axis[1]);
      EXPECT_NEAR(r.force[0], 0.0, 1e-12);
      EXPECT_NEAR(r.force[1], 0.0, 1e-12);
      EXPECT_NEAR(r.force[2], -1372.0, 1e-9);
      EXPECT_NEAR(r.moment[0], 17125.0 * axis[0] / n, 1e-7);
      EXPECT_NEAR(r.moment[1], 17125.0 * axis[1] / n, 1e-7);
      EXPECT_NEAR(r.moment[2], 0.0, 1e-9);
    }
  }
}

TEST(FeProblem, DefaultMomentCompressesTheAnteriorSideAndForcesAreLinear) {
  const DefectModel m = coarse_model();
  const int f = 2;
  const Grid3 eg = m.lattice.coarsened(f);
  const FaceNodes face = proximal_face(m, f);
  const auto forces = coupling_forces(eg, face, m.spec.load);
  // Traction f_z / area is linear in y (no x dependence for a moment about x) and most compressive
  // at +y.
  const std::size_t row = std::size_t(eg.nx + 1), layer = row * std::size_t(eg.ny + 1);
  double min_t = 1e300, min_y = 0, max_t = -1e300, max_y = 0;
  for (std::size_t q = 0; q < face.nodes.size(); ++q) {
    const std::size_t in = face.nodes[q] % layer;
    const double y = eg.origin[1] + double(in / row) * eg.h;
    const double t = forces[3 * face.nodes[q] + 2] / face.area_mm2[q];
    if (t < min_t) min_t = t, min_y = y;
    if (t > max_t) max_t = t, max_y = y;
  }
  EXPECT_GT(min_y, 9.0);   // most compressive near the anterior (+y) surface
  EXPECT_LT(max_y, -9.0);  // least compressive (tension) at the posterior surface
  EXPECT_LT(min_t, 0.0);
  EXPECT_GT(max_t, 0.0);   // the moment overcomes the axial load at the posterior side
  // Pure axial load: uniform traction -F/A.
  const auto axial = coupling_forces(eg, face, LoadSpec{1000.0, 0.0, {-1, 0, 0}});
  for (std::size_t q = 0; q < face.nodes.size(); ++q)
    EXPECT_NEAR(axial[3 * face.nodes[q] + 2] / face.area_mm2[q], -1000.0 / face.area_total_mm2, 1e-9);
}

TEST(FeProblem, ElasticAndPoroelasticProblemsOfTheModel) {
  const DefectModel m = coarse_model();
  const int f = 2;
  const ElementProperties props = block_average(m.lattice, m.labels, label_materials(m.spec.materials), f);
  const fgs::fem::ElasticProblem p = make_elastic_problem(m, f, props);
  const Grid3& eg = p.grid;
  ASSERT_EQ(p.youngs_MPa.size(), eg.size());
  ASSERT_EQ(p.fixed.size(), fgs::fem::num_nodes(eg));
  ASSERT_EQ(p.force_N.size(), 3 * fgs::fem::num_nodes(eg));
  // Distal face fixed, nothing else.
  std::size_t fixed = 0;
  for (int k = 0; k <= eg.nz; ++k)
    for (int j = 0; j <= eg.ny; ++j)
      for (int i = 0; i <= eg.nx; ++i) {
        const auto v = p.fixed[fgs::fem::node_index(eg, i, j, k)];
        EXPECT_EQ(v, k == 0 ? 7 : 0);
        fixed += v != 0;
      }
  EXPECT_EQ(fixed, std::size_t(eg.nx + 1) * (eg.ny + 1));
  EXPECT_THROW(make_elastic_problem(m, 1, props), std::invalid_argument);

  const fgs::fem::PoroelasticProblem pp = make_poroelastic_problem(m, f, props, 1.0, 4);
  ASSERT_EQ(pp.drained.size(), fgs::fem::num_nodes(eg));
  ASSERT_EQ(pp.biot_alpha.size(), eg.size());
  // Node on the callus sleeve's outer surface at +x mid-defect (r = 12.5): drained. A node inside the
  // scaffold pores, and a node on the marrow's cut end face at z = 0, are not.
  auto node_at = [&](double x, double y, double z) {
    return fgs::fem::node_index(eg, int(std::lround((x - eg.origin[0]) / eg.h)),
                                int(std::lround((y - eg.origin[1]) / eg.h)), int(std::lround(z / eg.h)));
  };
  EXPECT_EQ(pp.drained[node_at(12.0, 0.0, 35.0)], 0);  // inside the sleeve
  EXPECT_EQ(pp.drained[node_at(13.0, 0.0, 35.0)], 1);  // outer surface of the sleeve (r 12.5 -> node at 13)
  EXPECT_EQ(pp.drained[node_at(2.0, 2.0, 35.0)], 0);
  EXPECT_EQ(pp.drained[node_at(2.0, 2.0, 0.0)], 0);
  std::size_t drained = 0;
  for (auto d : pp.drained) drained += d;
  EXPECT_GT(drained, 500u);
}

TEST(FeProblem, TheCoarseModelSolvesAndBendsAsLoaded) {
  // 2 mm elements (1 mm sites, factor 2): about 16 k free dofs, well under a second.
  const DefectModel m = build_defect(test::coarse_spec(1.0), test::disk_scaffold(10.5, 30.0));
  const int f = 2;
  const ElementProperties props = block_average(m.lattice, m.labels, label_materials(m.spec.materials), f);
  const fgs::fem::ElasticProblem p = make_elastic_problem(m, f, props);
  fgs::fem::SolverOptions opt;
  opt.relative_tolerance = 1e-6;
  opt.threads = 1;
  const fgs::fem::ElasticSolution sol = fgs::fem::solve_elastic(p, opt);
  ASSERT_EQ(sol.status, fgs::core::SolveStatus::kConverged) << sol.iterations << " " << sol.relative_residual;
  const fgs::fem::ElementFields fields = fgs::fem::element_fields(p, sol.displacement_mm);
  // In the proximal cortex (z 55..65), the anterior (+y) wall is more stressed than the posterior.
  const Grid3& eg = p.grid;
  auto vm_at = [&](double x, double y, double z) {
    return fields.von_mises_MPa[eg.index(int((x - eg.origin[0]) / eg.h), int((y - eg.origin[1]) / eg.h), int(z / eg.h))];
  };
  EXPECT_GT(vm_at(0.5, 9.5, 60.5), vm_at(0.5, -9.5, 60.5));
  // The proximal end moves down (compression) on average.
  const FaceNodes face = proximal_face(m, f);
  double uz = 0;
  for (std::size_t q = 0; q < face.nodes.size(); ++q) uz += face.area_mm2[q] * sol.displacement_mm[3 * face.nodes[q] + 2];
  EXPECT_LT(uz / face.area_total_mm2, 0.0);
}

TEST(FeProblem, TheCoarsePoroelasticModelSolves) {
  // A short version of the case (12 mm defect, 9 mm segments, one screw each) with 3 mm elements:
  // about 3 k unknowns for the direct coupled solve.
  DefectSpec s = test::coarse_spec(1.0);
  s.mesh.grid_multiple = 6;
  s.mesh.fe_factor = 3;
  s.distal_segment_mm = s.proximal_segment_mm = 9.0;
  s.defect_length_mm = s.scaffold_height_mm = 12.0;
  s.plate.length_mm = 30.0;
  s.screws.count_per_segment = 1;
  s.screws.positions_mm = {4.0};
  const DefectModel m = build_defect(s, test::disk_scaffold(10.5, 12.0));
  const int f = 3;
  const ElementProperties props = block_average(m.lattice, m.labels, label_materials(m.spec.materials), f);
  const fgs::fem::PoroelasticProblem p = make_poroelastic_problem(m, f, props, 1.0, 2);
  fgs::fem::PoroelasticOptions opt;
  opt.linear_solver = fgs::fem::PoroLinearSolver::kDirect;
  const fgs::fem::PoroelasticSolution sol = fgs::fem::solve_poroelastic(p, opt);
  ASSERT_EQ(sol.status, fgs::core::SolveStatus::kConverged);
  // The callus around the scaffold at mid-defect is strained and carries fluid pressure; the fields
  // are finite everywhere.
  const Grid3& eg = p.solid.grid;
  double callus_strain = 0, callus_p = 0;
  for (std::size_t e = 0; e < eg.size(); ++e) {
    ASSERT_TRUE(std::isfinite(sol.octahedral_shear_strain[e]));
    ASSERT_TRUE(std::isfinite(sol.fluid_velocity_mm_per_s[e]));
    ASSERT_GE(sol.fluid_velocity_mm_per_s[e], 0.0f);
    if (p.solid.youngs_MPa[e] > 0 && p.solid.youngs_MPa[e] < 1.0f) {
      callus_strain = std::max(callus_strain, double(sol.octahedral_shear_strain[e]));
      callus_p = std::max(callus_p, std::abs(double(sol.pore_pressure_MPa[e])));
    }
  }
  EXPECT_GT(callus_strain, 0.0);
  EXPECT_GT(callus_p, 0.0);
}

TEST(FeProblem, LoadedTubeMatchesBeamTheoryAwayFromTheEnds) {
  // A bare cortical tube (OD 21, ID 15, 42 mm long, 1 mm sites = elements), distal end fixed, the
  // coupling forces on the proximal face. At mid-length sigma_zz = -F/A + M_x y / I_x - M_y x / I_y
  // (Navier), with A and I of the voxel section.
  DefectModel m;
  m.spec = test::coarse_spec(1.0);
  m.spec.load = LoadSpec{1372.0, 17125.0, {-0.6, 0.8, 0.0}};
  m.lattice = Grid3{24, 24, 42, 1.0, {-12.0, -12.0, 0.0}};
  m.labels.assign(m.lattice.size(), 0);
  m.proximal_end_k = 42;
  double area = 0, ixx = 0, iyy = 0;
  for (int k = 0; k < 42; ++k)
    for (int j = 0; j < 24; ++j)
      for (int i = 0; i < 24; ++i) {
        const auto c = m.lattice.center(i, j, k);
        const double r = std::hypot(c[0], c[1]);
        if (r < 7.5 || r >= 10.5) continue;
        m.labels[m.lattice.index(i, j, k)] = std::uint8_t(Label::kCortical);
        if (k == 0) area += 1.0, ixx += c[0] * c[0], iyy += c[1] * c[1];
      }
  const ElementProperties props = block_average(m.lattice, m.labels, label_materials(m.spec.materials), 1);
  const fgs::fem::ElasticProblem p = make_elastic_problem(m, 1, props);
  fgs::fem::SolverOptions opt;
  opt.relative_tolerance = 1e-8;
  opt.threads = 1;
  const auto sol = fgs::fem::solve_elastic(p, opt);
  ASSERT_EQ(sol.status, fgs::core::SolveStatus::kConverged);
  const double mx = 17125.0 * -0.6, my = 17125.0 * 0.8;
  const auto& cb = m.spec.materials.cortical_bone;
  const double lambda = cb.youngs_MPa * cb.poisson / ((1 + cb.poisson) * (1 - 2 * cb.poisson));
  const double mu = cb.youngs_MPa / (2 * (1 + cb.poisson));
  // Least-squares fit sigma_zz = a + b x + c y over the wall elements of the middle layer.
  double s[3][3] = {}, t[3] = {};
  const int k = 21;
  for (int j = 0; j < 24; ++j)
    for (int i = 0; i < 24; ++i) {
      if (m.labels[m.lattice.index(i, j, k)] == 0) continue;
      const auto e = fgs::fem::element_centre_strain(p, sol.displacement_mm, i, j, k);
      const double szz = lambda * (e[0] + e[1] + e[2]) + 2 * mu * e[2];
      const auto c = m.lattice.center(i, j, k);
      const double v[3] = {1.0, c[0], c[1]};
      for (int a = 0; a < 3; ++a) {
        t[a] += v[a] * szz;
        for (int b = 0; b < 3; ++b) s[a][b] += v[a] * v[b];
      }
    }
  // Solve the 3x3 normal equations (Cramer).
  auto det3 = [](double m3[3][3]) {
    return m3[0][0] * (m3[1][1] * m3[2][2] - m3[1][2] * m3[2][1]) -
           m3[0][1] * (m3[1][0] * m3[2][2] - m3[1][2] * m3[2][0]) +
           m3[0][2] * (m3[1][0] * m3[2][1] - m3[1][1] * m3[2][0]);
  };
  double coef[3];
  const double d = det3(s);
  for (int col = 0; col < 3; ++col) {
    double r[3][3];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) r[a][b] = b == col ? t[a] : s[a][b];
    coef[col] = det3(r) / d;
  }
  // Measured: axial term exact to 1e-5, bending terms within 0.4 % (hex8 at 3 elements per wall).
  EXPECT_NEAR(coef[0], -1372.0 / area, 1e-3 * 1372.0 / area);
  EXPECT_NEAR(coef[1], -my / ixx, 0.01 * std::abs(my / ixx));
  EXPECT_NEAR(coef[2], mx / iyy, 0.01 * std::abs(mx / iyy));
}

TEST(FeProblem, StiffCapAndDistributingCouplingAgreeAwayFromTheEnd) {
  // The tube of the beam test, 30 mm long. A linear traction on a prismatic tube already keeps plane
  // sections (Navier is exact there), so both couplings leave the end face plane to within a fraction
  // of its displacement, and mid-length stresses agree (Saint-Venant).
  DefectModel m;
  m.spec = test::coarse_spec(1.0);
  m.lattice = Grid3{24, 24, 30, 1.0, {-12.0, -12.0, 0.0}};
  m.labels.assign(m.lattice.size(), 0);
  m.proximal_end_k = 30;
  m.defect_k0 = m.defect_k1 = 10;
  for (int k = 0; k < 30; ++k)
    for (int j = 0; j < 24; ++j)
      for (int i = 0; i < 24; ++i) {
        const auto c = m.lattice.center(i, j, k);
        const double r = std::hypot(c[0], c[1]);
        if (r >= 7.5 && r < 10.5) m.labels[m.lattice.index(i, j, k)] = std::uint8_t(Label::kCortical);
      }
  const ElementProperties props = block_average(m.lattice, m.labels, label_materials(m.spec.materials), 1);
  struct Out {
    double warp, mean_uz;
    std::vector<double> vm_mid;
  };
  const FaceNodes face = proximal_face(m, 1);
  auto run = [&](const CouplingOptions& c) {
    const fgs::fem::ElasticProblem p = make_elastic_problem(m, 1, props, c);
    fgs::fem::SolverOptions opt;
    opt.relative_tolerance = 1e-9;
    opt.threads = 1;
    const auto sol = fgs::fem::solve_elastic(p, opt);
    EXPECT_EQ(sol.status, fgs::core::SolveStatus::kConverged);
    // Fit u_z = a + b x + c y (area-weighted): weighted RMS residual, and the mean |u_z|.
    const Grid3& eg = p.grid;
    const std::size_t row = std::size_t(eg.nx + 1), layer = row * std::size_t(eg.ny + 1);
    double s[3][3] = {}, t[3] = {}, mean = 0;
    std::vector<std::array<double, 4>> pts;
    for (std::size_t q = 0; q < face.nodes.size(); ++q) {
      const std::size_t in = face.nodes[q] % layer;
      const double x = eg.origin[0] + double(in % row) * eg.h, y = eg.origin[1] + double(in / row) * eg.h;
      const double w = face.area_mm2[q], uz = sol.displacement_mm[3 * face.nodes[q] + 2];
      pts.push_back({x, y, uz, w});
      mean += w * std::abs(uz) / face.area_total_mm2;
      const double v[3] = {1, x, y};
      for (int a = 0; a < 3; ++a) {
        t[a] += w * v[a] * uz;
        for (int b = 0; b < 3; ++b) s[a][b] += w * v[a] * v[b];
      }
    }
    for (int a = 0; a < 3; ++a)
      for (int r = a + 1; r < 3; ++r) {
        const double f = s[r][a] / s[a][a];
        for (int b = 0; b < 3; ++b) s[r][b] -= f * s[a][b];
        t[r] -= f * t[a];
      }
    double c3[3];
    for (int a = 2; a >= 0; --a) {
      double acc = t[a];
      for (int b = a + 1; b < 3; ++b) acc -= s[a][b] * c3[b];
      c3[a] = acc / s[a][a];
    }
    double num = 0;
    for (const auto& q : pts) {
      const double r = q[2] - (c3[0] + c3[1] * q[0] + c3[2] * q[1]);
      num += q[3] * r * r;
    }
    Out o{std::sqrt(num / face.area_total_mm2), mean, {}};
    const auto fields = fgs::fem::element_fields(p, sol.displacement_mm);
    for (int j = 0; j < 24; ++j)
      for (int i = 0; i < 24; ++i)
        if (m.labels[m.lattice.index(i, j, 15)]) o.vm_mid.push_back(fields.von_mises_MPa[eg.index(i, j, 15)]);
    return o;
  };
  const Out dist = run(CouplingOptions{});
  const Out cap = run(CouplingOptions{Coupling::kStiffCap, 2.0, 100.0});
  EXPECT_LT(dist.warp, 0.01 * dist.mean_uz);
  EXPECT_LT(cap.warp, 0.02 * cap.mean_uz);
  // Mid-length von Mises (15 mm from either end of a short tube whose fixed end also restrains the
  // Poisson contraction): measured within 1.8 % of the layer's peak.
  ASSERT_EQ(dist.vm_mid.size(), cap.vm_mid.size());
  const double peak = *std::max_element(dist.vm_mid.begin(), dist.vm_mid.end());
  for (std::size_t q = 0; q < dist.vm_mid.size(); ++q)
    EXPECT_NEAR(cap.vm_mid[q], dist.vm_mid[q], 0.03 * peak);
  EXPECT_THROW(run(CouplingOptions{Coupling::kStiffCap, 0.0, 100.0}), fgs::core::InputError);
}
