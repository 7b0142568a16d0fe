// End-to-end `fgscaffold stress` on the shipped defect at a coarse lattice (0.2 mm, 1 mm elements)
// with a paper design: stress.json is complete and consistent, and in elements of titanium only the
// scaffold stress D(Ti) eps equals the rule-of-mixtures element stress.
#include <gtest/gtest.h>

#include <cstring>
#include <nlohmann/json.hpp>

#include "cli_test_util.hpp"
#include "plot/format.hpp"

namespace {

using namespace fgs::test;
namespace fs = std::filesystem;

/// The float cell field `name` of a .vti written by io::encode_vti (raw appended, UInt64 headers).
std::vector<float> vti_field(const std::string& vti, const std::string& name) {
  const auto tag = vti.find("Name=\"" + name + "\"");
  EXPECT_NE(tag, std::string::npos) << name;
  if (tag == std::string::npos) return {};
  const auto off_at = vti.find("offset=\"", tag) + 8;
  const std::uint64_t offset = std::stoull(vti.substr(off_at, vti.find('"', off_at) - off_at));
  const std::size_t base = vti.find("<AppendedData encoding=\"raw\">");
  const std::size_t data = vti.find('_', base) + 1 + offset;
  std::uint64_t bytes = 0;
  std::memcpy(&bytes, vti.data() + data, sizeof bytes);
  std::vector<float> v(bytes / sizeof(float));
  std::memcpy(v.data(), vti.data() + data + sizeof bytes, bytes);
  return v;
}

TEST(StressCli, CoarseRealDefectGivesAConsistentReport) {
  const fs::path dir = test_dir("test_stress_cli");
  const fs::path defect = dir / "defect_coarse.toml";
  write_text(defect, replaced(read_text(fs::path(FGS_SOURCE_DIR) / "designs/defects/ovine_femur_30mm.toml"),
                              "lattice_mm = 0.1 ", "lattice_mm = 0.2 "));
  const fs::path run = dir / "run";
  fs::remove_all(run);
  const Result r = run_exe("stress " + (fs::path(FGS_SOURCE_DIR) / "designs/axial_uniform.toml").string() +
                               " --defect " + defect.string() + " --element-mm 1.0 --colour-max-MPa 150 --threads 2 --quiet --out " +
                               run.string(),
                           dir / "stderr.txt");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"stress.json", "manifest.json", "stress_xz.png", "stress_yz.png", "fields.vti"})
    EXPECT_TRUE(fs::exists(run / f)) << f;

  const auto s = nlohmann::json::parse(read_text(run / "stress.json"));
  EXPECT_EQ(s["design"], "axial_uniform");
  EXPECT_EQ(s["defect"], "ovine_femur_30mm");
  EXPECT_DOUBLE_EQ(s["element_mm"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(s["lattice_mm"].get<double>(), 0.2);
  EXPECT_EQ(s["solver"]["status"], "converged");
  EXPECT_LE(s["solver"]["relative_residual"].get<double>(), 1e-8);
  EXPECT_GT(s["solver"]["free_dofs"].get<long>(), 10000);
  EXPECT_DOUBLE_EQ(s["load"]["axial_N"].get<double>(), 1372.0);
  const auto& vm = s["scaffold_von_mises"];
  const double max = vm["max_MPa"], p999 = vm["p999_MPa"], p99 = vm["p99_MPa"];
  EXPECT_GT(p99, 1.0);
  EXPECT_LE(p99, p999);
  EXPECT_LE(p999, max);
  EXPECT_LT(max, 2000.0) << "a gait load does not stress titanium beyond its strength by far";
  EXPECT_GT(vm["scaffold_elements"].get<long>(), 100);
  EXPECT_NEAR(s["porosity"]["voxel_in_defect"].get<double>(), 0.45, 0.02);
  // The scaffold's peak is at the side away from the plate (+x), as in the paper.
  EXPECT_EQ(vm["peak_quadrant"].get<std::string>().rfind("+x", 0), 0u) << vm["peak_quadrant"];
  // Its height above the scaffold's bottom face, which sits on the 20 mm distal segment (model z = 20).
  EXPECT_GE(vm["peak_height_mm"].get<double>(), 0.0);
  EXPECT_LE(vm["peak_height_mm"].get<double>(), 30.0);
  EXPECT_NEAR(vm["peak_height_mm"].get<double>(), vm["peak_mm"][2].get<double>() - 20.0, 1e-9);
  EXPECT_DOUBLE_EQ(s["maps_colour_max_MPa"].get<double>(), 150.0);

  // The paper's Figs. 7-8 layout: one row per stress run, x-z and y-z columns.
  const fs::path panel = dir / "panel_stress.png";
  fs::remove(panel);
  const Result p = run_exe("panel " + dir.string() + " --kind stress --rows run --quiet --out " + panel.string(),
                           dir / "stderr.txt");
  ASSERT_EQ(p.exit_code, 0) << p.err;
  EXPECT_EQ(fgs::plot::read_png(read_text(panel)).width, 36 + 2 * (320 + 8) + 8);  // two 320 px columns
  const Result bad = run_exe("stress " + (fs::path(FGS_SOURCE_DIR) / "designs/axial_uniform.toml").string() +
                                 " --defect " + defect.string() + " --colour-max-MPa -1 --quiet --out " + (dir / "bad").string(),
                             dir / "stderr.txt");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("'--colour-max-MPa' = -1"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "bad"));

  // Per element: where the element is titanium only, D(Ti) eps is the element's own stress.
  const std::string vti = read_text(run / "fields.vti");
  const auto fraction = vti_field(vti, "scaffold_fraction");
  const auto mixture = vti_field(vti, "von_mises_MPa");
  const auto scaffold = vti_field(vti, "scaffold_von_mises_MPa");
  ASSERT_EQ(fraction.size(), mixture.size());
  ASSERT_EQ(fraction.size(), scaffold.size());
  std::size_t solid = 0, partial = 0;
  double peak = 0;
  for (std::size_t e = 0; e < fraction.size(); ++e) {
    if (fraction[e] == 1.0f) {
      ++solid;
      EXPECT_NEAR(scaffold[e], mixture[e], 1e-4 * std::max(1.0f, mixture[e])) << "element " << e;
    } else if (fraction[e] > 0.0f) {
      ++partial;
      // Softer tissue shares the strain: the mixture stress is below the titanium one.
      EXPECT_LE(mixture[e], scaffold[e] * (1 + 1e-5) + 1e-6) << "element " << e;
    } else {
      EXPECT_EQ(scaffold[e], 0.0f) << "no scaffold stress outside the scaffold";
    }
    peak = std::max(peak, double(scaffold[e]));
  }
  EXPECT_GT(solid, 10u) << "the comparison needs all-titanium elements";
  EXPECT_GT(partial, 100u);
  EXPECT_NEAR(peak, max, 1e-3 * max) << "the reported peak is the largest element value";
}

}  // namespace
