// The Ceres porosity closure: the six paper designs, every lattice, infeasibility rules, the radial
// Types' extreme pore sizes, and the voxel check.
#include <gtest/gtest.h>

#include <cmath>

#include "geometry/lattice.hpp"
#include "porosity/closure.hpp"

using namespace fgs;
using namespace fgs::geometry;
using porosity::ClosureOptions;

namespace {

/// The paper's designs as in designs/*.toml (cubic square struts, fixed cell size solved).
Design paper(const std::string& name) {
  Design d;
  d.name = name;
  d.lattice = {LatticeType::kCubicSquare, Grading::kStrut, 3.4, 0.5, 0.0};
  d.closure.variable = ClosureVariable::kCellSize;
  if (name == "axial_uniform") {
    d.profile.family = ProfileFamily::kUniform;
    d.profile.pore_mm = 1.6;
  } else if (name == "axial_type1" || name == "axial_type2") {
    d.profile.family = ProfileFamily::kAxial;
    d.profile.axial_mode = AxialMode::kSymmetric;
    const bool t1 = name == "axial_type1";
    d.profile.axial = {Shape::kCosine, t1 ? 0.65 : 2.55, t1 ? 2.55 : 0.65, 2.0, {}, {}};
  } else if (name == "radial_uniform") {
    d.profile.family = ProfileFamily::kUniform;
    d.profile.pore_mm = 1.5;
  } else {
    d.profile.family = ProfileFamily::kRadial;
    const bool t1 = name == "radial_type1";
    d.profile.radial = {Shape::kPower, t1 ? 1.85 : 0.55, t1 ? 0.50 : 2.05, 2.0, {}, {}};
  }
  return d;
}

}  // namespace

class PaperDesign : public ::testing::TestWithParam<const char*> {};

TEST_P(PaperDesign, ClosesTo45PercentModelAndVoxels) {
  const Design d = paper(GetParam());
  ClosureOptions opt;
  opt.voxel_mm = 0.1;
  const auto r = porosity::close(d, opt);
  ASSERT_EQ(r.status, core::SolveStatus::kConverged) << r.infeasible_rule;
  EXPECT_NEAR(r.model_porosity, r.model_target, 1e-4);
  EXPECT_NEAR(r.voxel_porosity, 0.45, 0.005);  // within 0.5 percentage points at 0.1 mm
  EXPECT_LE(std::abs(r.model_target - 0.45), 0.01);
  const auto e = extremes(r.solved);
  EXPECT_GE(e.min_pore_mm, 0.3);
  EXPECT_GE(e.min_strut_mm, 0.3 - 1e-9);
  // Without the voxel check the smooth model alone is at the target.
  const auto m = porosity::close(d);
  ASSERT_EQ(m.status, core::SolveStatus::kConverged);
  EXPECT_NEAR(m.model_porosity, 0.45, 1e-4);
  EXPECT_FALSE(m.ceres_summary.empty());
}

INSTANTIATE_TEST_SUITE_P(SixDesigns, PaperDesign,
                         ::testing::Values("axial_uniform", "axial_type1", "axial_type2", "radial_uniform",
                                           "radial_type1", "radial_type2"));

TEST(Closure, UniformCubicMatchesTheClosedForm) {
  // 45 % porosity = 55 % solid: t / a = 0.5334, pore 0.4666 a.
  const auto r = porosity::close(paper("axial_uniform"));
  ASSERT_EQ(r.status, core::SolveStatus::kConverged);
  EXPECT_NEAR(1.6 / r.value, 0.4666, 2e-4);
}

TEST(Closure, SolvedDesignClosesToTheSameValue) {
  ClosureOptions opt;
  opt.voxel_mm = 0.1;
  const auto r = porosity::close(paper("radial_type2"), opt);
  ASSERT_EQ(r.status, core::SolveStatus::kConverged);
  const auto again = porosity::close(r.design, opt);
  ASSERT_EQ(again.status, core::SolveStatus::kConverged);
  EXPECT_EQ(again.value, r.value);
  EXPECT_EQ(again.voxel_labels, r.voxel_labels);
  EXPECT_EQ(again.voxel_corrections, 0);
}

TEST(Closure, ASolvedClosureRebuiltFromItsValueIsTheSameDesign) {
  // What another process rebuilds from the value and model offset sent to it: the solved design and
  // its prepared field bit for bit (here with a voxel correction, so the offset is not zero).
  ClosureOptions opt;
  opt.voxel_mm = 0.1;
  for (const char* name : {"radial_type2", "axial_type1"}) {
    const Design unsolved = paper(name);
    const auto r = porosity::close(unsolved, opt);
    ASSERT_EQ(r.status, core::SolveStatus::kConverged) << name;
    const auto b = porosity::rebuild_solved(unsolved, r.value, r.design.closure.model_offset, opt);
    ASSERT_EQ(b.status, core::SolveStatus::kConverged);
    EXPECT_EQ(b.value, r.value);
    EXPECT_EQ(b.design.lattice.cell_mm, r.design.lattice.cell_mm) << name;
    EXPECT_EQ(b.design.closure.model_offset, r.design.closure.model_offset);
    EXPECT_EQ(b.model_porosity, r.model_porosity) << name;
    std::vector<std::uint8_t> rebuilt(r.voxel_grid.size(), 0);
    voxelize(b.solved, r.voxel_grid, rebuilt);
    EXPECT_EQ(rebuilt, r.voxel_labels) << name;
  }
  const auto r = porosity::close(paper("radial_type2"), opt);
  EXPECT_NE(r.design.closure.model_offset, 0.0) << "the check above should cover a voxel correction";
}

TEST(Closure, RadialTypesNeedDifferentExtremes) {
  // What this generator needs (fixed cell size, graded strut thickness, struts >= 0.3 mm):
  // 1. With a linear radial blend, the paper's Type 1 extremes (1.85 -> 0.50 mm) cannot reach 45 %:
  //    the dense periphery dominates the area-weighted porosity. Type 2 (0.55 -> 2.05 mm) can.
  Design t1 = paper("radial_type1"), t2 = paper("radial_type2");
  t1.profile.radial.shape = t2.profile.radial.shape = Shape::kLinear;
  const auto r1 = porosity::close(t1), r2 = porosity::close(t2);
  EXPECT_EQ(r1.status, core::SolveStatus::kInfeasible);
  EXPECT_EQ(r1.infeasible_key, "closure.min_strut_mm");
  EXPECT_EQ(r2.status, core::SolveStatus::kConverged);
  // 2. Same cell size (3.0 mm) and same large pore (1.85 mm): the small pore each Type needs at 45 %.
  Design a = t1, b = t2;
  a.lattice.cell_mm = b.lattice.cell_mm = 3.0;
  a.profile.radial = {Shape::kLinear, 1.85, 0.5, 2.0, {}, {}};  // centre large, solve the edge
  a.closure.variable = ClosureVariable::kPoreEnd;
  b.profile.radial = {Shape::kLinear, 0.5, 1.85, 2.0, {}, {}};  // edge large, solve the centre
  b.closure.variable = ClosureVariable::kPoreStart;
  const auto ra = porosity::close(a), rb = porosity::close(b);
  ASSERT_EQ(ra.status, core::SolveStatus::kConverged);
  ASSERT_EQ(rb.status, core::SolveStatus::kConverged);
  EXPECT_NEAR(ra.value, 1.17, 0.02);  // Type 1 needs a 1.17 mm periphery
  EXPECT_NEAR(rb.value, 0.48, 0.02);  // Type 2 gets by with a 0.48 mm centre
  // 3. Same small pore (0.5 mm): Type 2 needs 1.84 mm at the periphery; Type 1 cannot close at all.
  b.profile.radial = {Shape::kLinear, 0.5, 1.0, 2.0, {}, {}};
  b.closure.variable = ClosureVariable::kPoreEnd;
  const auto rc = porosity::close(b);
  ASSERT_EQ(rc.status, core::SolveStatus::kConverged);
  EXPECT_NEAR(rc.value, 1.84, 0.02);
  a.profile.radial = {Shape::kLinear, 1.0, 0.5, 2.0, {}, {}};
  a.closure.variable = ClosureVariable::kPoreStart;
  EXPECT_EQ(porosity::close(a).status, core::SolveStatus::kInfeasible);
}

TEST(Closure, InfeasibleDesignsNameTheLimitingRule) {
  Design d = paper("axial_uniform");
  d.profile.pore_mm = 0.2;  // below the 0.3 mm minimum pore for every cell size
  auto r = porosity::close(d);
  EXPECT_EQ(r.status, core::SolveStatus::kInfeasible);
  EXPECT_EQ(r.infeasible_key, "closure.min_pore_mm");
  d = paper("axial_type1");
  d.closure.target_porosity = 0.6;  // needs struts thinner than 0.3 mm at the 2.55 mm pores
  r = porosity::close(d);
  EXPECT_EQ(r.status, core::SolveStatus::kInfeasible);
  EXPECT_EQ(r.infeasible_key, "closure.min_strut_mm");
  EXPECT_NE(r.infeasible_rule.find("0.3"), std::string::npos);
  d.closure.min_strut_mm = 0.05;  // relaxing the limit makes it feasible
  EXPECT_EQ(porosity::close(d).status, core::SolveStatus::kConverged);
  // Pore scale with a fixed cell: 45 % needs pores larger than the cell allows with 1.2 mm struts.
  d = paper("axial_type2");
  d.closure.variable = ClosureVariable::kPoreScale;
  d.lattice.cell_mm = 3.0;
  d.closure.min_strut_mm = 1.2;
  r = porosity::close(d);
  EXPECT_EQ(r.status, core::SolveStatus::kInfeasible);
  EXPECT_EQ(r.infeasible_key, "closure.min_strut_mm");
}

namespace {
struct Case {
  LatticeType type;
  Grading grading;
  ClosureVariable var;
  ProfileFamily family;
};
const Case kCases[] = {
      {LatticeType::kCubicRound, Grading::kStrut, ClosureVariable::kCellSize, ProfileFamily::kAxial},
      {LatticeType::kCubicSquare, Grading::kCell, ClosureVariable::kStrutRatio, ProfileFamily::kAxial},
      {LatticeType::kCubicRound, Grading::kCell, ClosureVariable::kStrutRatio, ProfileFamily::kRadial},
      {LatticeType::kSchwarzP, Grading::kStrut, ClosureVariable::kCellSize, ProfileFamily::kRadial},
      {LatticeType::kSchwarzP, Grading::kCell, ClosureVariable::kLevel, ProfileFamily::kAxial},
      {LatticeType::kGyroid, Grading::kCell, ClosureVariable::kLevel, ProfileFamily::kAxial},
      {LatticeType::kGyroid, Grading::kCell, ClosureVariable::kLevel, ProfileFamily::kRadial},
      {LatticeType::kCubicSquare, Grading::kStrut, ClosureVariable::kPoreScale, ProfileFamily::kAxialRadial},
      {LatticeType::kSchwarzP, Grading::kStrut, ClosureVariable::kPoreEnd, ProfileFamily::kAxial},
      {LatticeType::kGyroid, Grading::kStrut, ClosureVariable::kCellSize, ProfileFamily::kRadial},
};
}  // namespace

class EveryLattice : public ::testing::TestWithParam<int> {};

TEST_P(EveryLattice, ClosesModelAndVoxels) {
  {
    const Case& c = kCases[GetParam()];
    Design d;
    d.envelope = {14.0, 12.0, 0.0};  // 5-7 cells across: the smooth model neglects cut cells
    d.lattice.type = c.type;
    d.lattice.grading = c.grading;
    d.lattice.cell_mm = 2.5;
    d.lattice.strut_ratio = 0.5;
    d.lattice.level = 0.0;
    d.closure.variable = c.var;
    d.closure.target_porosity = 0.55;
    d.closure.min_strut_mm = 0.2;
    d.profile.family = c.family;
    d.profile.axial = {Shape::kCosine, 0.7, 1.3, 2.0, {}, {}};
    d.profile.radial = c.family == ProfileFamily::kAxialRadial ? Profile1D{Shape::kLinear, 1.0, 0.8, 2.0, {}, {}}
                                                              : Profile1D{Shape::kLinear, 1.3, 0.7, 2.0, {}, {}};
    ClosureOptions opt;
    opt.voxel_mm = 0.1;
    const auto r = porosity::close(d, opt);
    const std::string what = std::string(to_string(c.type)) + "/" + to_string(c.grading) + "/" + to_string(c.var);
    ASSERT_EQ(r.status, core::SolveStatus::kConverged) << what << ": " << r.infeasible_rule;
    EXPECT_NEAR(r.model_porosity, r.model_target, 1e-4) << what;
    // Smooth model and voxels agree before any correction to about one percentage point.
    EXPECT_LT(std::abs(r.model_target - 0.55), 0.012) << what;
    // Graded cell size: strut layers enter or leave the envelope as the ratio changes, so the voxel
    // porosity moves in steps of a few points (see ClosureOptions::voxel_mm); strut grading meets 0.5.
    const double tol = c.grading == Grading::kCell && c.family == ProfileFamily::kAxial ? 0.03 : 0.005;
    EXPECT_NEAR(r.voxel_porosity, 0.55, tol) << what;
  }
}

INSTANTIATE_TEST_SUITE_P(Closure, EveryLattice, ::testing::Range(0, int(std::size(kCases))));

TEST(Closure, OptionsAreValidated) {
  ClosureOptions opt;
  opt.panels = 2;
  EXPECT_THROW(porosity::close(Design{}, opt), std::invalid_argument);
  Design bad;
  bad.closure.target_porosity = 1.5;
  EXPECT_THROW(porosity::close(bad), std::invalid_argument);
}
