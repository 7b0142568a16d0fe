// End-to-end checks of `fgscaffold search` and `fgscaffold pareto` on bad input (exit status 2, one
// line naming file, key and rule, nothing written).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {
const fs::path kTmp = fs::path(FGS_BINARY_DIR) / "test-search-cli";

// This test's own folder: ctest -j runs the tests of this file as concurrent processes, which must not
// share the study file or the captured stderr.
fs::path own_dir() {
  return kTmp / ::testing::UnitTest::GetInstance()->current_test_info()->name();
}

int run(const std::string& args, std::string* err) {
  fs::create_directories(own_dir());
  const fs::path log = own_dir() / "stderr.txt";
  const std::string cmd = std::string(FGS_EXE) + " " + args + " 2> " + log.string() + " > /dev/null";
  const int status = std::system(cmd.c_str());
  std::ifstream in(log);
  std::stringstream s;
  s << in.rdbuf();
  if (err) *err = s.str();
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

fs::path study_with(const std::string& from, const std::string& to) {
  std::ifstream in(fs::path(FGS_SOURCE_DIR) / "designs/studies/femur_axial.toml");
  std::stringstream s;
  s << in.rdbuf();
  std::string text = s.str();
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos);
  text.replace(at, from.size(), to);
  // Keep relative paths valid: write beside the provided studies' folder level.
  const fs::path dir = own_dir(), p = dir / "studies" / "bad.toml";
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
  fs::create_directories(dir / "defects");
  fs::copy_file(fs::path(FGS_SOURCE_DIR) / "designs/defects/ovine_femur_30mm.toml",
                dir / "defects/ovine_femur_30mm.toml", fs::copy_options::overwrite_existing);
  for (const char* d : {"axial_type1.toml", "axial_type2.toml", "axial_uniform.toml"})
    fs::copy_file(fs::path(FGS_SOURCE_DIR) / "designs" / d, dir / d,
                  fs::copy_options::overwrite_existing);
  return p;
}
}  // namespace

TEST(SearchCli, UnknownObjectiveIsBadInput) {
  const fs::path study = study_with("name = \"ingrowth\"", "name = \"bone_volume\"");
  const fs::path out = kTmp / "out-unknown";
  std::string err;
  EXPECT_EQ(run("pareto " + study.string() + " --quiet --out " + out.string(), &err), 2);
  EXPECT_NE(err.find("objectives[0].name"), std::string::npos) << err;
  EXPECT_NE(err.find("registered objective"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(SearchCli, ClosureVariableCannotBeSearched) {
  const fs::path study = study_with("key = \"profile.axial.exponent\"", "key = \"lattice.cell_mm\"");
  std::string err;
  EXPECT_EQ(run("search " + study.string() + " --quiet --out " + (kTmp / "out-closure").string(), &err), 2);
  EXPECT_NE(err.find("closure variable"), std::string::npos) << err;
}

TEST(SearchCli, MissingStudyFileIsBadInput) {
  std::string err;
  EXPECT_EQ(run("pareto " + (kTmp / "nope.toml").string() + " --quiet", &err), 2);
  EXPECT_FALSE(err.empty());
}

TEST(SearchCli, LatticeMustMatchTheDefect) {
  const fs::path study = study_with("lattice_mm = 0.1\nfe_update", "lattice_mm = 0.2\nfe_update");
  std::string err;
  EXPECT_EQ(run("pareto " + study.string() + " --quiet --out " + (kTmp / "out-lattice").string(), &err), 2);
  EXPECT_NE(err.find("fidelity.lattice_mm"), std::string::npos) << err;
}
