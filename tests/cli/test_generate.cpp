// End-to-end `fgscaffold generate`: outputs, same input same bytes, the solved design regenerates the
// same geometry, bad input and infeasible designs exit 2 and write nothing.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace fs = std::filesystem;

namespace {

const char* kSmall = R"(schema_version = 1
name = "small"

[envelope]
diameter_mm = 12.0
height_mm = 10.0

[lattice]
type = "cubic_square"
grading = "strut"
cell_mm = 2.0

[profile]
family = "axial"

[profile.axial]
mode = "symmetric"
shape = "cosine"
pore_start_mm = 0.7
pore_end_mm = 1.3

[closure]
variable = "cell_size"
)";

// This test's own folder: ctest -j runs the tests of this file as concurrent processes, which must not
// share the captured stderr or the input files.
fs::path scratch() {
  fs::path p = fs::path(FGS_BINARY_DIR) / "test_generate_scratch" /
               ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::create_directories(p);
  return p;
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

int run(const std::string& args) {
  const std::string cmd = std::string(FGS_EXE) + " " + args + " --quiet 2>" +
                          (scratch() / "stderr.txt").string();
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST(Generate, WritesTheRunFolderDeterministically) {
  const fs::path dir = scratch();
  write_text(dir / "small.toml", kSmall);
  const fs::path a = dir / "run_a", b = dir / "run_b", c = dir / "run_c";
  fs::remove_all(a);
  fs::remove_all(b);
  fs::remove_all(c);
  ASSERT_EQ(run("generate " + (dir / "small.toml").string() + " --out " + a.string() + " --threads 2"), 0)
      << read_bytes(dir / "stderr.txt");
  for (const char* f : {"small.stl", "small.vti", "design.toml", "summary.json", "manifest.json",
                        "section_xz_mid.png", "section_xy_top.png", "profile_z.png", "profile_r.png"})
    EXPECT_TRUE(fs::exists(a / f)) << f;
  const auto summary = nlohmann::json::parse(read_bytes(a / "summary.json"));
  EXPECT_EQ(summary["status"], "converged");
  EXPECT_NEAR(summary["closure"]["model_porosity"].get<double>(),
              summary["closure"]["model_target"].get<double>(), 1e-4);
  EXPECT_NEAR(summary["voxels"]["porosity"].get<double>(), 0.45, 0.005);
  EXPECT_GE(summary["lattice"]["min_pore_mm"].get<double>(), 0.3);
  EXPECT_TRUE(summary["stl"]["triangles"].get<long>() > 0);
  EXPECT_TRUE(summary.contains("timings_s"));
  // Same input, same bytes (everything but the timings).
  ASSERT_EQ(run("generate " + (dir / "small.toml").string() + " --out " + b.string() + " --threads 1"), 0);
  for (const char* f : {"small.stl", "small.vti", "design.toml", "section_xz_mid.png", "profile_z.svg"})
    EXPECT_EQ(read_bytes(a / f), read_bytes(b / f)) << f;
  auto sa = summary, sb = nlohmann::json::parse(read_bytes(b / "summary.json"));
  sa.erase("timings_s");
  sb.erase("timings_s");
  EXPECT_EQ(sa, sb);
  // The solved design generates the same geometry again.
  ASSERT_EQ(run("generate " + (a / "design.toml").string() + " --out " + c.string()), 0)
      << read_bytes(dir / "stderr.txt");
  EXPECT_EQ(read_bytes(a / "small.vti"), read_bytes(c / "small.vti"));
  EXPECT_EQ(read_bytes(a / "design.toml"), read_bytes(c / "design.toml"));
}

TEST(Generate, BadInputExitsTwoAndWritesNothing) {
  const fs::path dir = scratch();
  const fs::path out = dir / "run_bad";
  fs::remove_all(out);
  std::string bad = kSmall;
  bad.replace(bad.find("cell_mm = 2.0"), 13, "cell_mm = -1.5");
  write_text(dir / "bad.toml", bad);
  EXPECT_EQ(run("generate " + (dir / "bad.toml").string() + " --out " + out.string()), 2);
  const std::string err = read_bytes(dir / "stderr.txt");
  EXPECT_NE(err.find("lattice.cell_mm"), std::string::npos) << err;
  EXPECT_NE(err.find("-1.5"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out));
  // Missing file.
  EXPECT_EQ(run("generate " + (dir / "missing.toml").string() + " --out " + out.string()), 2);
  EXPECT_FALSE(fs::exists(out));
  // Infeasible: 0.2 mm pores are below the 0.3 mm minimum.
  std::string infeasible = kSmall;
  infeasible.replace(infeasible.find("pore_start_mm = 0.7"), 19, "pore_start_mm = 0.2");
  write_text(dir / "infeasible.toml", infeasible);
  EXPECT_EQ(run("generate " + (dir / "infeasible.toml").string() + " --out " + out.string()), 2);
  EXPECT_NE(read_bytes(dir / "stderr.txt").find("min_pore_mm"), std::string::npos);
  EXPECT_FALSE(fs::exists(out));
  // Bad option value (on a valid design, so that the option is what fails).
  write_text(dir / "small.toml", kSmall);
  EXPECT_EQ(run("generate " + (dir / "small.toml").string() + " --voxel-mm 0 --out " + out.string()), 2);
  EXPECT_NE(read_bytes(dir / "stderr.txt").find("voxel"), std::string::npos) << read_bytes(dir / "stderr.txt");
  EXPECT_FALSE(fs::exists(out));
}
