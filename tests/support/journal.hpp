#pragma once
/// What a study journal (the evaluation cache file) holds, for the tests that kill, stop or share a
/// study: its complete records (lines ending in '\n', with a key field) and the distinct keys among
/// them. Equal counts mean no evaluation is in the journal twice.
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

namespace fgs::test {

struct JournalCount {
  std::size_t records = 0;
  std::size_t keys = 0;
  bool unique() const { return records == keys; }
};

inline JournalCount count_journal(const std::filesystem::path& cache) {
  std::ifstream in(cache, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  const std::string text = s.str();
  JournalCount count;
  std::set<std::string> keys;
  std::size_t start = 0;
  for (std::size_t end; (end = text.find('\n', start)) != std::string::npos; start = end + 1) {
    const std::string line = text.substr(start, end - start);
    const auto tab1 = line.find('\t'), tab2 = line.find('\t', tab1 + 1);
    if (tab1 == std::string::npos || tab2 == std::string::npos) continue;
    ++count.records;
    keys.insert(line.substr(tab1 + 1, tab2 - tab1 - 1));
  }
  count.keys = keys.size();
  return count;
}

}  // namespace fgs::test
