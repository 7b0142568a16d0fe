// Lattice fields, solid-fraction models, profiles, phase integration and voxelisation.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <vector>

#include "geometry/lattice.hpp"
#include "geometry/local_model.hpp"

using namespace fgs;
using namespace fgs::geometry;

namespace {

Design uniform_design(LatticeType type, Grading grading, double pore, double cell, double ratio_or_level) {
  Design d;
  d.lattice.type = type;
  d.lattice.grading = grading;
  d.profile.family = ProfileFamily::kUniform;
  d.profile.pore_mm = pore;
  d.lattice.cell_mm = cell;
  if (type == LatticeType::kCubicSquare || type == LatticeType::kCubicRound) d.lattice.strut_ratio = ratio_or_level;
  else d.lattice.level = ratio_or_level;
  d.closure.variable = grading == Grading::kStrut ? ClosureVariable::kCellSize
                       : (type == LatticeType::kCubicSquare || type == LatticeType::kCubicRound)
                           ? ClosureVariable::kStrutRatio
                           : ClosureVariable::kLevel;
  return d;
}

/// Solid fraction of one full cell of side a counted on n^3 midpoints (cell placed off the origin).
double counted_fraction(const SolvedDesign& s, double a, int n) {
  std::size_t solid = 0;
  const double x0 = 0.37 * a, y0 = -0.81 * a, z0 = 0.5 * s.design.envelope.height_mm + 0.23 * a;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        solid += solid_at(s, x0 + a * (i + 0.5) / n, y0 + a * (j + 0.5) / n, z0 + a * (k + 0.5) / n);
  return double(solid) / (double(n) * n * n);
}

}  // namespace

TEST(SolidFraction, CubicSquareMatchesVoxelCounting) {
  for (double tau : {0.15, 0.3, 0.5334, 0.7, 0.85}) {
    const double a = 2.0, pore = (1.0 - tau) * a;
    const auto s = prepare(uniform_design(LatticeType::kCubicSquare, Grading::kStrut, pore, a, 0.5));
    const double model = cubic_solid_fraction(LatticeType::kCubicSquare, tau);
    EXPECT_NEAR(counted_fraction(s, a, 90), model, 2e-3) << "t/a = " << tau;
  }
  EXPECT_NEAR(cubic_solid_fraction(LatticeType::kCubicSquare, 0.5334), 0.55, 1e-4);
}

TEST(SolidFraction, CubicRoundMatchesVoxelCounting) {
  for (double dr : {0.2, 0.4, 0.6056, 0.8, 0.95}) {
    const double a = 2.0, pore = (1.0 - dr) * a;
    const auto s = prepare(uniform_design(LatticeType::kCubicRound, Grading::kStrut, pore, a, 0.5));
    const double model = cubic_solid_fraction(LatticeType::kCubicRound, dr);
    EXPECT_NEAR(counted_fraction(s, a, 90), model, 2e-3) << "d/a = " << dr;
  }
  EXPECT_NEAR(cubic_solid_fraction(LatticeType::kCubicRound, 2 * 0.3028), 0.55, 1e-3);
}

TEST(SolidFraction, GyroidMatchesVoxelCounting) {
  for (double t : {-1.1, -0.6, 0.0, 0.156, 0.6, 1.1}) {
    const double pore = 1.0;
    const auto s = prepare(uniform_design(LatticeType::kGyroid, Grading::kCell, pore, 1.0, t));
    const double a = pore / s.tpms_pore_fraction;
    EXPECT_NEAR(counted_fraction(s, a, 80), tpms_solid_fraction(LatticeType::kGyroid, t), 3e-3) << "t = " << t;
  }
}

TEST(SolidFraction, GyroidWithGradedLevelUsesTheInverseTable) {
  // Strut grading: the level follows from pore / cell through the tabulated inscribed sphere.
  for (double t : {-0.8, 0.156, 0.7}) {
    const double a = 2.0, pore = a * pore_fraction(LatticeType::kGyroid, t);
    EXPECT_NEAR(gyroid_level_from_pore_fraction(pore / a), t, 0.01);
    const auto s = prepare(uniform_design(LatticeType::kGyroid, Grading::kStrut, pore, a, 0.0));
    EXPECT_NEAR(counted_fraction(s, a, 60), tpms_solid_fraction(LatticeType::kGyroid, t), 6e-3) << "t = " << t;
  }
}

TEST(SolidFraction, SchwarzPMatchesVoxelCounting) {
  for (double t : {-0.9, -0.5, 0.0, 0.17, 0.5, 0.9}) {
    // Strut grading: the level follows from the window width, cos(pi p / a) = t.
    const double a = 2.0, pore = a * std::acos(t) / M_PI;
    const auto s = prepare(uniform_design(LatticeType::kSchwarzP, Grading::kStrut, pore, a, 0.0));
    // The reference polynomial fit is good to about 0.5 % solid fraction at |t| = 0.5.
    EXPECT_NEAR(counted_fraction(s, a, 80), tpms_solid_fraction(LatticeType::kSchwarzP, t), 5e-3) << "t = " << t;
    // Cell grading at the same level gives the same cell and fraction.
    const auto c = prepare(uniform_design(LatticeType::kSchwarzP, Grading::kCell, pore, 1.0, t));
    EXPECT_NEAR(pore / c.tpms_pore_fraction, a, 1e-9);
  }
}

TEST(PoreFraction, GyroidInscribedSphereByBruteForce) {
  // Independent check: the nearest void/solid boundary point to the room centre (pi/4, pi/4, pi/4),
  // found on a dense grid of the phase cube, sets the sphere diameter (one cell = 2 pi).
  for (double t : {-0.5, 0.156, 0.6}) {
    const int n = 100;
    const double c = M_PI / 4, half = 1.8, step = 2 * half / n;
    auto F = [](double x, double y, double z) {
      return std::sin(x) * std::cos(y) + std::sin(y) * std::cos(z) + std::sin(z) * std::cos(x);
    };
    double best = 1e9;
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const double x = c - half + i * step, y = c - half + j * step, z = c - half + k * step;
          if (F(x, y, z) > t) continue;  // solid point: distance to the centre bounds the radius
          best = std::min(best, std::sqrt((x - c) * (x - c) + (y - c) * (y - c) + (z - c) * (z - c)));
        }
    const double brute = 2.0 * best / (2.0 * M_PI);
    EXPECT_NEAR(pore_fraction(LatticeType::kGyroid, t), brute, 2.0 * step / (2.0 * M_PI)) << "t = " << t;
  }
  // At solid fraction 0.55 (level 0.156) the sphere is 0.404 a (the reference quotes about 0.424 a).
  EXPECT_NEAR(pore_fraction(LatticeType::kGyroid, 0.156), 0.404, 0.003);
  // More solid, smaller pores; the solid network at level t is the void network at -t.
  EXPECT_GT(pore_fraction(LatticeType::kGyroid, -0.5), pore_fraction(LatticeType::kGyroid, 0.5));
  EXPECT_DOUBLE_EQ(strut_fraction(LatticeType::kGyroid, 0.3), pore_fraction(LatticeType::kGyroid, -0.3));
  // At level 0 the two networks are congruent.
  EXPECT_NEAR(pore_fraction(LatticeType::kGyroid, 0.0), strut_fraction(LatticeType::kGyroid, 0.0), 1e-9);
}

TEST(PoreFraction, SchwarzPWindowWidth) {
  EXPECT_NEAR(pore_fraction(LatticeType::kSchwarzP, 0.0), 0.5, 1e-12);
  EXPECT_NEAR(pore_fraction(LatticeType::kSchwarzP, 0.3) + strut_fraction(LatticeType::kSchwarzP, 0.3), 1.0, 1e-12);
  // The window is the void along y at x = a/2, z = 0: check on the field itself.
  const double a = 2.0, t = 0.3, pore = a * std::acos(t) / M_PI;
  const auto s = prepare(uniform_design(LatticeType::kSchwarzP, Grading::kStrut, pore, a, 0.0));
  const double zc = 0.5 * s.design.envelope.height_mm;
  EXPECT_FALSE(solid_at(s, 0.5 * a, 0.5 * pore - 1e-6, zc));
  EXPECT_TRUE(solid_at(s, 0.5 * a, 0.5 * pore + 1e-6, zc));
}

TEST(Profile, FamiliesAndShapes) {
  Design d;
  d.envelope = {20.0, 30.0, 0.0};
  d.profile.family = ProfileFamily::kAxial;
  d.profile.axial_mode = AxialMode::kSymmetric;
  d.profile.axial = {Shape::kCosine, 0.65, 2.55, 2.0, {}, {}};
  EXPECT_NEAR(pore_size(d, 3.0, 0.0), 0.65, 1e-12);
  EXPECT_NEAR(pore_size(d, 3.0, 30.0), 0.65, 1e-12);
  EXPECT_NEAR(pore_size(d, 3.0, 15.0), 2.55, 1e-12);
  EXPECT_NEAR(pore_size(d, 3.0, 7.5), 0.5 * (0.65 + 2.55), 1e-12);
  EXPECT_NEAR(pore_size(d, 3.0, 7.5), pore_size(d, 3.0, 22.5), 1e-12);  // symmetric
  d.profile.axial_mode = AxialMode::kMonotone;
  d.profile.axial.shape = Shape::kLinear;
  EXPECT_NEAR(pore_size(d, 0.0, 30.0), 2.55, 1e-12);
  EXPECT_NEAR(pore_size(d, 0.0, 15.0), 1.6, 1e-12);
  d.profile.family = ProfileFamily::kRadial;
  d.profile.radial = {Shape::kPower, 1.85, 0.5, 2.0, {}, {}};
  EXPECT_NEAR(pore_size(d, 0.0, 1.0), 1.85, 1e-12);
  EXPECT_NEAR(pore_size(d, 10.0, 1.0), 0.5, 1e-12);
  EXPECT_NEAR(pore_size(d, 5.0, 1.0), 1.85 + (0.5 - 1.85) * 0.25, 1e-12);
  d.profile.radial = {Shape::kPiecewise, 0, 0, 2.0, {0.0, 0.3, 1.0}, {1.0, 2.0, 0.5}};
  EXPECT_NEAR(pore_size(d, 3.0, 1.0), 2.0, 1e-12);
  EXPECT_NEAR(pore_size(d, 1.5, 1.0), 1.5, 1e-12);
  EXPECT_NEAR(pore_size(d, 10.0, 1.0), 0.5, 1e-12);
  // Combined: axial pores times a radial factor; hollow envelope measures s_r from the inner wall.
  d.envelope.inner_diameter_mm = 10.0;
  d.profile.family = ProfileFamily::kAxialRadial;
  d.profile.axial = {Shape::kLinear, 1.0, 2.0, 2.0, {}, {}};
  d.profile.radial = {Shape::kLinear, 1.0, 0.5, 2.0, {}, {}};
  EXPECT_NEAR(pore_size(d, 5.0, 30.0), 2.0, 1e-12);
  EXPECT_NEAR(pore_size(d, 10.0, 30.0), 1.0, 1e-12);
  EXPECT_NEAR(pore_size(d, 7.5, 0.0), 0.75, 1e-12);
}

TEST(CellGrading, PhaseIsTheIntegralOfTheInverseCellSize) {
  // Linear pore (hence cell) size along z: u(H) - u(0) = H / (a1 - a0) ln(a1 / a0).
  Design d = uniform_design(LatticeType::kCubicSquare, Grading::kCell, 1.0, 1.0, 0.5);
  d.profile.family = ProfileFamily::kAxial;
  d.profile.axial_mode = AxialMode::kMonotone;
  d.profile.axial = {Shape::kLinear, 0.6, 1.8, 2.0, {}, {}};
  const auto s = prepare(d);
  const double a0 = 0.6 / 0.5, a1 = 1.8 / 0.5, H = d.envelope.height_mm;
  EXPECT_NEAR(s.phase_z.back() - s.phase_z.front(), H / (a1 - a0) * std::log(a1 / a0), 1e-9);
  // Mid-height is the phase origin: a strut layer (solid across the section) lies there.
  EXPECT_NEAR(s.phase_z[s.phase_z.size() / 2], 0.0, 1e-9);
  // Layers of struts are one local cell apart: the next layer above z = H/2 is where u = 1.
  std::size_t i = s.phase_z.size() / 2;
  while (s.phase_z[i] < 1.0) ++i;
  const double z1 = H * double(i) / double(s.phase_z.size() - 1);
  const double a_mid = (0.6 + 1.2 * 0.5) / 0.5;
  EXPECT_GT(z1 - 0.5 * H, a_mid * 0.95);  // the cell grows upwards: a bit more than a(H/2)
  EXPECT_LT(z1 - 0.5 * H, a_mid * 1.2);
  const double x_pore = 0.5 * (a_mid * 0.5) + 0.5 * (a_mid * 0.5);  // inside a window at mid-height
  EXPECT_TRUE(solid_at(s, x_pore, 0.0, z1));      // on the layer: an x strut
  EXPECT_FALSE(solid_at(s, x_pore, x_pore, z1));  // between the layer's struts: a window
}

TEST(Voxelize, LeavesCellsOutsideTheEnvelopeAndFollowsTheOffset) {
  Design d = uniform_design(LatticeType::kCubicSquare, Grading::kStrut, 1.0, 2.0, 0.5);
  d.envelope = {6.0, 5.0, 2.0};
  const auto s = prepare(d);
  const core::Grid3 g = scaffold_grid(s, 0.1);
  EXPECT_EQ(g.nx, 60);
  EXPECT_EQ(g.nz, 50);
  std::vector<std::uint8_t> a(g.size(), 7);
  voxelize(s, g, a);
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const auto c = g.center(i, j, k);
        const double r = std::hypot(c[0], c[1]);
        const auto v = a[g.index(i, j, k)];
        if (r > 3.0 || r < 1.0) EXPECT_EQ(v, 7);
        else EXPECT_TRUE(v == std::uint8_t(core::Label::kScaffold) || v == std::uint8_t(core::Label::kPore));
      }
  // The same scaffold placed at (2.0, -1.0, 3.0) in a larger grid: same labels, shifted by (20, -10, 30).
  core::Grid3 big{100, 100, 100, 0.1, {-5.0, -5.0, 0.0}};
  std::vector<std::uint8_t> b(big.size(), 0);
  voxelize(s, big, b, {2.0, -1.0, 3.0});
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const auto v = a[g.index(i, j, k)];
        const auto w = b[big.index(i + 40, j + 10, k + 30)];
        if (v == 7) EXPECT_EQ(w, 0);
        else EXPECT_EQ(w, v);
      }
}

TEST(Voxelize, IndependentOfThreadCount) {
  Design d;
  d.envelope = {10.0, 8.0, 0.0};
  d.profile.family = ProfileFamily::kRadial;
  d.profile.radial = {Shape::kLinear, 0.6, 1.4, 2.0, {}, {}};
  d.lattice = {LatticeType::kCubicRound, Grading::kStrut, 2.2, 0.5, 0.0};
  const auto s = prepare(d);
  const auto g = scaffold_grid(s, 0.1);
  std::vector<std::uint8_t> one(g.size(), 0), two(g.size(), 0);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  voxelize(s, g, one);
  omp_set_num_threads(3);
  voxelize(s, g, two);
  omp_set_num_threads(saved);
  EXPECT_EQ(one, two);
}

TEST(Voxelize, PaperScaffoldFitsInLittleMemory) {
  Design d;  // defaults: Ø21 x 30 mm
  const auto s = prepare(d);
  const auto g = scaffold_grid(s, 0.1);
  EXPECT_EQ(g.size(), std::size_t(210) * 210 * 300);
  EXPECT_LT(g.size() * sizeof(std::uint8_t), std::size_t(100) << 20);  // one byte per voxel
}

TEST(Validate, NamesTheKey) {
  Design d;
  EXPECT_TRUE(validate(d).ok());
  d.envelope.inner_diameter_mm = 25.0;
  EXPECT_EQ(validate(d).key, "envelope.inner_diameter_mm");
  d = Design{};
  d.lattice.type = LatticeType::kGyroid;
  EXPECT_TRUE(validate(d).ok());  // graded level at a fixed cell
  d.lattice.grading = Grading::kCell;
  EXPECT_EQ(validate(d).key, "closure.variable");  // the cell size follows the profile
  d.profile.family = ProfileFamily::kAxialRadial;
  d.profile.axial = d.profile.radial = {Shape::kLinear, 1.0, 1.0, 2.0, {}, {}};
  EXPECT_EQ(validate(d).key, "lattice.grading");
  d = Design{};
  d.closure.variable = ClosureVariable::kLevel;
  EXPECT_EQ(validate(d).key, "closure.variable");
  d = Design{};
  d.profile.family = ProfileFamily::kRadial;
  d.profile.radial = {Shape::kPiecewise, 1, 1, 2, {0.0, 0.5}, {1.0, 2.0}};
  EXPECT_EQ(validate(d).key, "profile.radial.s");
  d.profile.radial.s = {0.0, 1.0};
  d.profile.radial.values = {1.0};
  EXPECT_EQ(validate(d).key, "profile.radial.pore_mm");
}

TEST(Lattice, AxialPhaseIsTheLatticesOwnRowCoordinate) {
  // On the line x = a/2, y = 0 of a square-strut lattice only the horizontal struts along x are met:
  // solid exactly where u_z is within the strut half-width of an integer.
  for (auto grading : {geometry::Grading::kStrut, geometry::Grading::kCell}) {
    geometry::Design d;
    d.name = "phase";
    d.envelope.diameter_mm = 10.0;
    d.envelope.height_mm = 6.0;
    d.lattice.cell_mm = 2.0;
    d.profile.family = geometry::ProfileFamily::kAxial;
    d.profile.axial.start = 0.8;
    d.profile.axial.end = 1.6;
    d.lattice.grading = grading;
    d.lattice.strut_ratio = 0.4;
    if (grading == geometry::Grading::kCell) d.closure.variable = geometry::ClosureVariable::kStrutRatio;
    const auto solved = geometry::prepare(d);
    int solid = 0, checked = 0;
    for (int n = 0; n < 600; ++n) {
      const double z = 0.005 + n * 0.01;
      const double u = geometry::axial_phase(solved, 0.0, z);
      const double pore = geometry::pore_size(d, 0.0, z);
      const double cell = grading == geometry::Grading::kStrut ? d.lattice.cell_mm : pore / (1.0 - d.lattice.strut_ratio);
      const double half = grading == geometry::Grading::kStrut ? 0.5 * (cell - pore) / cell : 0.5 * d.lattice.strut_ratio;
      const double f = std::abs(u - std::round(u));
      if (std::abs(f - half) < 1e-3) continue;  // too close to a strut face to tell
      // x = a/2 in lattice units is 0.5 for kStrut; for kCell the cell is local: x = a(z)/2.
      const bool s = geometry::solid_at(solved, 0.5 * cell, 0.0, z);
      EXPECT_EQ(s, f < half) << "z " << z << " u " << u;
      solid += s;
      ++checked;
    }
    EXPECT_GT(solid, 50);
    EXPECT_GT(checked - solid, 50);
  }
}
