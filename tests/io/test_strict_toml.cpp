#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "core/error.hpp"
#include "io/strict_toml.hpp"

using fgs::core::InputError;
using fgs::io::StrictDocument;

namespace {
std::string error_of(const std::string& text, void (*read)(const StrictDocument&)) {
  try {
    auto doc = StrictDocument::from_string(text, "d.toml");
    read(doc);
    doc.finish();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
void read_basic(const StrictDocument& doc) {
  auto root = doc.root();
  root.number("height_mm", {0.0, 100.0, true});
  root.string_or("kind", "a", {"a", "b"});
  if (auto t = root.table_opt("profile")) t->numbers("pore_mm", 1, 4, {0.0, 10.0});
}
}  // namespace

TEST(StrictToml, AcceptsValidDocument) {
  EXPECT_EQ(error_of("height_mm = 30\nkind = 'b'\n[profile]\npore_mm = [1, 2.5]\n", read_basic), "");
}

TEST(StrictToml, UnknownKeyIsNamedWithPath) {
  EXPECT_EQ(error_of("height_mm = 30\n[profile]\npore_mm = [1]\ncolour = 3\n", read_basic),
            "d.toml: key 'profile.colour' = 3: unknown key");
}

TEST(StrictToml, RangeTypeAndChoiceErrors) {
  EXPECT_EQ(error_of("height_mm = -1\n", read_basic),
            "d.toml: key 'height_mm' = -1: must be in (0, 100]");
  EXPECT_EQ(error_of("height_mm = 'tall'\n", read_basic),
            "d.toml: key 'height_mm' = \"tall\": must be a number");
  EXPECT_EQ(error_of("height_mm = 3\nkind = 'c'\n", read_basic),
            "d.toml: key 'kind' = \"c\": must be one of: a, b");
  EXPECT_EQ(error_of("height_mm = 3\n[profile]\npore_mm = [1, 20]\n", read_basic),
            "d.toml: key 'profile.pore_mm[1]' = 20: must be in [0, 10]");
  EXPECT_EQ(error_of("kind = 'a'\n", read_basic),
            "d.toml: key 'height_mm': is required (a number, must be in (0, 100])");
}

TEST(StrictToml, MalformedAndMissingFile) {
  std::string msg = error_of("height_mm = = 3\n", read_basic);
  EXPECT_NE(msg.find("d.toml: malformed TOML at line 1"), std::string::npos) << msg;
  try {
    StrictDocument::from_file("no/such/file.toml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "no/such/file.toml: file not found");
  }
}

TEST(StrictToml, HugeFileIsRefusedUnread) {
  const std::string path = std::string(FGS_BINARY_DIR) + "/test_strict_toml_huge.toml";
  {
    std::ofstream out(path, std::ios::binary);
    const std::string line = "# " + std::string(1022, 'x') + "\n";
    for (int i = 0; i < 17 * 1024; ++i) out << line;  // 17 MiB of comments
  }
  try {
    StrictDocument::from_file(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.rule(), "is larger than 16 MiB: not an input file");
  }
  std::remove(path.c_str());
}

TEST(StrictToml, NonFiniteNumbersAreNamed) {
  EXPECT_NE(error_of("height_mm = nan\n", read_basic).find("= nan: must be a finite number, in (0, 100]"), std::string::npos);
  EXPECT_NE(error_of("height_mm = -inf\n", read_basic).find("= -inf: must be a finite number"), std::string::npos);
  EXPECT_NE(error_of("height_mm = 1\n[profile]\npore_mm = [1, inf]\n", read_basic).find("profile.pore_mm[1]' = inf: must be a finite"),
            std::string::npos);
}

TEST(StrictToml, MessagesStayOnOneLine) {
  const std::string msg = error_of("height_mm = 1\nkind = \"a\\nb\"\n", read_basic);
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  EXPECT_NE(msg.find("\"a\\nb\""), std::string::npos) << msg;
}
