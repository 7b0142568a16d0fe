#include <gtest/gtest.h>

#include <filesystem>

#include "io/run_folder.hpp"

namespace fs = std::filesystem;

TEST(RunFolder, NothingAppearsUntilCommit) {
  fs::path dir = fs::temp_directory_path() / "fgs_test_run_folder";
  fs::remove_all(dir);
  {
    fgs::io::RunFolder run(dir);
    run.write("a.txt", "hello");
    EXPECT_FALSE(fs::exists(dir));
  }  // abandoned: staging removed, nothing written
  EXPECT_FALSE(fs::exists(dir));
  for (const auto& e : fs::directory_iterator(dir.parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".fgs_test_run_folder.partial"), std::string::npos);
  {
    fgs::io::RunFolder run(dir);
    run.write("sub/b.txt", "world");
    run.commit();
  }
  EXPECT_EQ(fgs::io::read_file(dir / "sub/b.txt"), "world");
  EXPECT_FALSE(fs::exists(dir / "a.txt"));
  fs::remove_all(dir);
}
