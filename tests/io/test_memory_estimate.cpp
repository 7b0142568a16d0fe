// The up-front memory estimates (evaluate/preflight.hpp) and the check that refuses a run: sizes
// counted without building anything, the key to change named, the limits compared.
#include <gtest/gtest.h>

#include <cstdio>

#include "core/error.hpp"
#include "core/memory.hpp"
#include "evaluate/preflight.hpp"
#include "io/defect_io.hpp"
#include "io/design_io.hpp"

using namespace fgs;

namespace {
const std::string kSource = FGS_SOURCE_DIR;
defect::DefectSpec shipped_defect() { return io::load_defect(kSource + "/designs/defects/ovine_femur_30mm.toml"); }
geometry::Design axial_type2() { return io::load_design(kSource + "/designs/axial_type2.toml"); }
}  // namespace

TEST(MemoryEstimate, LatticeSitesAreTheDefectModelsGrid) {
  // 320 x 280 x 700 sites: x from -18 to 14 mm (plate side and the callus, 1 mm margin, multiples of
  // 20 sites), y +-14 mm, z the 70 mm of bone and defect (defect::build_defect); at 0.2 mm the 350
  // layers are rounded up to 360.
  EXPECT_DOUBLE_EQ(evaluate::defect_lattice_sites(shipped_defect(), 21.0), 320.0 * 280.0 * 700.0);
  auto coarse = shipped_defect();
  coarse.mesh.lattice_mm = 0.2;
  EXPECT_DOUBLE_EQ(evaluate::defect_lattice_sites(coarse, 21.0), 180.0 * 160.0 * 360.0);
}

TEST(MemoryEstimate, CalibratedRunsAreCoveredWithoutGrossExcess) {
  // Peak RSS measured with /usr/bin/time -v (docs/reliability.md): the estimate must not be below
  // it and not more than 1.6 times it.
  const auto design = axial_type2();
  const auto spec = shipped_defect();
  auto coarse = spec;
  coarse.mesh.lattice_mm = 0.2;
  struct Case {
    const char* name;
    double estimate, measured_kb;
  };
  evaluate::Fidelity f;
  f.lattice_mm = 0.1;
  f.fe_element_mm = 1.0;
  f.stimulus = evaluate::StimulusModel::kPoroelastic;
  evaluate::Fidelity f02 = f;
  f02.lattice_mm = 0.2;
  evaluate::Fidelity f02_04 = f02;
  f02_04.fe_element_mm = 0.4;
  evaluate::Fidelity f02_04_el = f02_04;
  f02_04_el.stimulus = evaluate::StimulusModel::kElasticDrained;
  evaluate::Fidelity f_el = f;
  f_el.stimulus = evaluate::StimulusModel::kElasticDrained;
  evaluate::Fidelity f05_el = f_el;
  f05_el.fe_element_mm = 0.5;
  const auto radial = io::load_design(kSource + "/designs/radial_type1.toml");
  // Peak RSS in kB as /usr/bin/time -v reports it.
  const Case cases[] = {
      {"generate 0.1 mm", evaluate::estimate_generate(design, 0.1, 0.1).bytes, 185588},
      {"generate 0.2 mm", evaluate::estimate_generate(design, 0.2, 0.2).bytes, 53804},
      {"generate radial Type 1, 0.1 mm", evaluate::estimate_generate(radial, 0.1, 0.1).bytes, 271316},
      {"stress 0.5 mm", evaluate::estimate_stress(design, spec, 5).bytes, 365148},
      {"stress 1.0 mm", evaluate::estimate_stress(design, spec, 10).bytes, 129416},
      {"stress 1.0 mm, 0.2 lattice", evaluate::estimate_stress(design, coarse, 5).bytes, 73944},
      {"stress 0.4 mm, 0.2 lattice", evaluate::estimate_stress(design, coarse, 2).bytes, 648468},
      {"evaluate 1.0 mm poroelastic", evaluate::estimate_evaluation(design, spec, f).bytes, 1052124},
      {"evaluate 1.0 mm elastic", evaluate::estimate_evaluation(design, spec, f_el).bytes, 1051900},
      {"evaluate 1.0 mm elastic, no checkpoints", evaluate::estimate_evaluation(design, spec, f_el, false).bytes, 704156},
      {"evaluate 0.5 mm elastic", evaluate::estimate_evaluation(design, spec, f05_el).bytes, 1184720},
      {"evaluate 1.0 mm poroelastic, 0.2 lattice", evaluate::estimate_evaluation(design, coarse, f02).bytes, 327000},
      {"evaluate 0.4 mm elastic, 0.2 lattice", evaluate::estimate_evaluation(design, coarse, f02_04_el).bytes, 1115624},
      {"evaluate 0.4 mm poroelastic, 0.2 lattice", evaluate::estimate_evaluation(design, coarse, f02_04).bytes, 1764996},
  };
  for (const auto& c : cases) {
    std::printf("%-42s measured %7.1f MB  estimate %7.1f MB  (x%.2f)\n", c.name, c.measured_kb * 1.024e-3,
                c.estimate * 1e-6, c.estimate / (c.measured_kb * 1024));
    EXPECT_GE(c.estimate, c.measured_kb * 1024) << c.name;
    EXPECT_LE(c.estimate, 1.6 * c.measured_kb * 1024) << c.name;
  }
}

TEST(MemoryEstimate, TinyLatticeIsRefusedByNameWithoutBuildingIt) {
  auto spec = shipped_defect();
  spec.mesh.lattice_mm = 0.001;
  const auto e = evaluate::estimate_stress(axial_type2(), spec, spec.mesh.fe_factor);
  EXPECT_GT(e.bytes, 1e13);  // 6.45e13 sites
  try {
    evaluate::check_memory(e, 0, {"design.toml", "defect.toml", ""});
    FAIL() << "no machine has that";
  } catch (const core::InputError& err) {
    EXPECT_EQ(err.file(), "defect.toml");
    EXPECT_EQ(err.key(), "mesh.lattice_mm");
    EXPECT_EQ(err.value(), "0.001");
    EXPECT_NE(err.rule().find("this machine has"), std::string::npos) << err.what();
  }
}

TEST(MemoryEstimate, LimitNamesTheFeMeshWhenTheLatticeFits) {
  const auto design = axial_type2();
  const auto spec = shipped_defect();
  const auto e = evaluate::estimate_stress(design, spec, 1);  // 0.1 mm elements: 64.5 M of them
  EXPECT_GT(e.fe.bytes, e.lattice.bytes);
  try {
    evaluate::check_memory(e, 2e9, {"design.toml", "defect.toml", ""});
    FAIL();
  } catch (const core::InputError& err) {
    EXPECT_EQ(err.file(), "");  // the command line
    EXPECT_EQ(err.key(), "--element-mm");
    EXPECT_EQ(err.value(), "0.1");
    EXPECT_NE(err.rule().find("--max-memory-gb limit of 2.00 GB"), std::string::npos) << err.what();
  }
  // Under the limit: accepted. Two at once need twice as much.
  EXPECT_NO_THROW(evaluate::check_memory(evaluate::estimate_stress(design, spec, 5), 2e9, {}));
  EXPECT_THROW(evaluate::check_memory(evaluate::estimate_stress(design, spec, 5), 2e9, {}, 8), core::InputError);
}

TEST(MemoryEstimate, GenerateNamesTheVoxelSizeOrTheEnvelope) {
  auto design = axial_type2();
  auto e = evaluate::estimate_generate(design, 0.01, 0.01);
  EXPECT_EQ(e.lattice.key, "--voxel-mm");
  design.envelope.diameter_mm = design.envelope.height_mm = 900;
  e = evaluate::estimate_generate(design, 0.1, 0.1);
  EXPECT_EQ(e.lattice.key, "envelope.diameter_mm");
  EXPECT_EQ(e.lattice.source, evaluate::KeySource::kDesign);
}

TEST(MemoryEstimate, AvailableMemoryAndPeakAreRead) {
  const auto available = core::available_memory_bytes();
  ASSERT_TRUE(available.has_value());
  EXPECT_GT(*available, 0u);
  EXPECT_GT(core::peak_rss_bytes(), 0u);
  EXPECT_EQ(core::format_gigabytes(1.234e9), "1.23 GB");
  EXPECT_EQ(core::format_gigabytes(812.4e9), "812 GB");
}

TEST(DesignFitsDefect, TallerThanTheGapNamesTheDesignKey) {
  auto design = axial_type2();
  design.envelope.height_mm = 40;
  try {
    evaluate::check_design_fits_defect(design, shipped_defect(), {"d.toml", "f.toml", ""});
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.file(), "d.toml");
    EXPECT_EQ(e.key(), "envelope.height_mm");
    EXPECT_EQ(e.value(), "40");
  }
  EXPECT_NO_THROW(evaluate::check_design_fits_defect(axial_type2(), shipped_defect(), {}));
}
