#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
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

namespace {
fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(FGS_BINARY_DIR) / "test_run_folder" / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

/// A small tmpfs at `dir` (size e.g. "64k", options e.g. "ro"); false where mounting is not allowed.
bool mount_tmpfs(const fs::path& dir, const std::string& options) {
  return ::mount("tmpfs", dir.c_str(), "tmpfs", 0, options.c_str()) == 0;
}

struct Unmount {
  fs::path dir;
  ~Unmount() { ::umount2(dir.c_str(), MNT_DETACH); }
};
}  // namespace

TEST(RunFolder, ReplacingAnOldRunIsOneStep) {
  const fs::path dir = scratch("replace") / "run";
  {
    fgs::io::RunFolder run(dir);
    run.write("manifest.json", "{}");
    run.write("a.txt", "old");
    run.commit();
  }
  {
    fgs::io::RunFolder run(dir);
    run.write("manifest.json", "{}");
    run.write("b.txt", "new");
    run.commit();
  }
  EXPECT_FALSE(fs::exists(dir / "a.txt"));
  EXPECT_EQ(fgs::io::read_file(dir / "b.txt"), "new");
  for (const auto& e : fs::directory_iterator(dir.parent_path()))
    EXPECT_EQ(e.path().filename(), "run") << "nothing else is left beside the run folder";
}

TEST(RunFolder, NeverReplacesAFileOrAFolderThatIsNotARunFolder) {
  const fs::path dir = scratch("foreign");
  std::ofstream(dir / "notes.txt") << "keep";
  fs::create_directories(dir / "thesis");
  std::ofstream(dir / "thesis" / "chapter1.tex") << "keep";
  EXPECT_THROW(fgs::io::RunFolder(dir / "notes.txt"), fgs::core::InputError);
  EXPECT_THROW(fgs::io::RunLock(dir / "thesis"), fgs::core::InputError);
  EXPECT_EQ(fgs::io::read_file(dir / "thesis" / "chapter1.tex"), "keep");
  EXPECT_EQ(fgs::io::read_file(dir / "notes.txt"), "keep");
  fs::create_directories(dir / "empty");
  EXPECT_NO_THROW(fgs::io::RunLock(dir / "empty"));  // an empty folder may become a run folder
}

TEST(RunFolder, StagingLeftByAKilledProcessIsRemoved) {
  const fs::path dir = scratch("stale");
  // A process that has ended: its staging folder, its old-run folder and a temporary file.
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  const std::string dead = std::to_string(child);
  fs::create_directories(dir / (".run.partial." + dead));
  fs::create_directories(dir / (".run.old." + dead));
  std::ofstream(dir / ("ckpt.bin.tmp." + dead)) << "half";
  fs::create_directories(dir / ".other.partial.1");  // another run folder's: left alone
  { fgs::io::RunFolder run(dir / "run"); }
  fgs::io::write_file_atomic(dir / "ckpt.bin", "whole");
  EXPECT_FALSE(fs::exists(dir / (".run.partial." + dead)));
  EXPECT_FALSE(fs::exists(dir / (".run.old." + dead)));
  EXPECT_FALSE(fs::exists(dir / ("ckpt.bin.tmp." + dead)));
  EXPECT_TRUE(fs::exists(dir / ".other.partial.1"));
  EXPECT_EQ(fgs::io::read_file(dir / "ckpt.bin"), "whole");
}

TEST(RunLock, ASecondClaimIsRefusedAndTheLockGoesWithTheFirst) {
  const fs::path dir = scratch("lock") / "sub" / "run";
  {
    fgs::io::RunLock first(dir);
    EXPECT_TRUE(fs::exists(dir.parent_path() / ".run.lock"));
    try {
      fgs::io::RunLock second(dir);
      FAIL() << "two claims on one run folder";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("in use by another fgscaffold process (pid " + std::to_string(::getpid())),
                std::string::npos)
          << e.what();
    }
  }
  EXPECT_FALSE(fs::exists(dir.parent_path())) << "the folders made for the lock are removed when left empty";
  fgs::io::RunLock again(dir);
}

TEST(RunFolder, ReadFileNamesWhatIsWrong) {
  const fs::path dir = scratch("read");
  try {
    fgs::io::read_file(dir);
    FAIL();
  } catch (const fgs::core::InputError& e) {
    EXPECT_EQ(e.rule(), "is a folder, not a file");
  }
  try {
    fgs::io::read_file(dir / "missing");
    FAIL();
  } catch (const fgs::core::InputError& e) {
    EXPECT_EQ(e.rule(), "file not found");
  }
}

TEST(RunFolder, FullDiskNamesTheFileAndLeavesNothing) {
  const fs::path dir = scratch("full");
  if (!mount_tmpfs(dir, "size=64k")) GTEST_SKIP() << "tmpfs cannot be mounted here (needs root)";
  Unmount unmount{dir};
  try {
    fgs::io::RunFolder run(dir / "run");
    run.write("small.txt", "fits");
    run.write("big.bin", std::string(1 << 20, 'x'));
    run.commit();
    FAIL() << "1 MiB fitted in 64 KiB";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "run" / "big.bin").string() + ": No space left on device"),
              std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(fs::is_empty(dir)) << "no run folder, no staging folder";
  EXPECT_THROW(fgs::io::write_file_atomic(dir / "ckpt.bin", std::string(1 << 20, 'x')), std::runtime_error);
  EXPECT_TRUE(fs::is_empty(dir)) << "no temporary file";
}

TEST(RunFolder, ReadOnlyFolderIsRefusedUpFront) {
  const fs::path dir = scratch("readonly");
  if (!mount_tmpfs(dir, "size=64k,ro")) GTEST_SKIP() << "tmpfs cannot be mounted here (needs root)";
  Unmount unmount{dir};
  try {
    fgs::io::RunLock lock(dir / "run");
    FAIL();
  } catch (const fgs::core::InputError& e) {
    EXPECT_EQ(e.key(), "--out");
    EXPECT_NE(e.rule().find("not writable: Read-only file system"), std::string::npos) << e.what();
  }
  EXPECT_THROW(fgs::io::RunFolder(dir / "run"), std::runtime_error);
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(RunFolder, FilesStayInsideTheRunFolder) {
  const fs::path dir = scratch("inside") / "run";
  fgs::io::RunFolder run(dir);
  EXPECT_THROW(run.write("../outside.txt", "x"), std::invalid_argument);
  EXPECT_THROW(run.write("sub/../../outside.txt", "x"), std::invalid_argument);
  EXPECT_THROW(run.write((dir.parent_path() / "absolute.txt").string(), "x"), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir.parent_path() / "outside.txt"));
  EXPECT_FALSE(fs::exists(dir.parent_path() / "absolute.txt"));
  EXPECT_NO_THROW(run.write("sub/inside.txt", "x"));
}

TEST(RunFolder, TrailingSlashNamesTheSameFolder) {
  const fs::path dir = scratch("slash");
  {
    fgs::io::RunLock lock(dir.string() + "/run/");
    fgs::io::RunFolder run(dir.string() + "/run/");
    run.write("manifest.json", "{}");
    run.commit();
    EXPECT_EQ(run.final_dir(), dir / "run");
  }
  EXPECT_TRUE(fs::exists(dir / "run" / "manifest.json"));
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename(), "run");
  for (const auto& e : fs::directory_iterator(dir / "run")) EXPECT_EQ(e.path().filename(), "manifest.json");
}
