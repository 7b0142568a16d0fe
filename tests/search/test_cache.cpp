#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "analytic.hpp"
#include "search/cache.hpp"
#include "search/pareto.hpp"

using namespace fgs::search;
namespace fs = std::filesystem;

namespace {
fs::path temp_file(const std::string& name) {
  const fs::path dir = fs::path(FGS_BINARY_DIR) / "test-search-tmp";
  fs::create_directories(dir);
  const fs::path p = dir / name;
  fs::remove(p);
  return p;
}

ParetoOptions small_sweep() {
  ParetoOptions o;
  o.subproblems = 8;
  o.chains = 2;
  o.anchor_search.max_evaluations = 120;
  o.sweep_search.max_evaluations = 60;
  o.threads = 1;
  return o;
}
}  // namespace

TEST(CacheLine, RoundTripsValuesAndText) {
  Outcome o;
  o.ok = false;
  o.reason = "closure failed:\tpore < 0.3 mm\nline two \\ end";
  o.objectives = {1.0 / 3.0, -1e-300, INFINITY};
  o.constraints = {0.0};
  o.time_s = 12.5;
  const std::string line = format_cache_line("key\twith tab", o);
  ASSERT_EQ(line.back(), '\n');
  EXPECT_EQ(line.find('\n'), line.size() - 1);
  auto parsed = parse_cache_line(line.substr(0, line.size() - 1));
  ASSERT_TRUE(parsed);
  EXPECT_EQ(parsed->first, "key\twith tab");
  EXPECT_EQ(parsed->second.ok, false);
  EXPECT_EQ(parsed->second.reason, o.reason);
  EXPECT_EQ(parsed->second.objectives[0], o.objectives[0]);  // bit-exact
  EXPECT_EQ(parsed->second.objectives[1], o.objectives[1]);
  EXPECT_TRUE(std::isinf(parsed->second.objectives[2]));
  EXPECT_EQ(parsed->second.constraints, o.constraints);
  EXPECT_EQ(parsed->second.time_s, 12.5);
}

TEST(CacheLine, RejectsMalformedLines) {
  EXPECT_FALSE(parse_cache_line(""));
  EXPECT_FALSE(parse_cache_line("fgs-cache-1\tk\t1\t0\t2\t1.0"));  // truncated
  EXPECT_FALSE(parse_cache_line("other\tk\t1\t0\t0\t0\t"));
  EXPECT_TRUE(parse_cache_line("fgs-cache-1\tk\t1\t0\t0\t0\t"));
}

TEST(FileCache, PersistsAndCutsAPartialLastRecordOff) {
  const fs::path path = temp_file("persist.cache");
  Outcome a;
  a.objectives = {1, 2};
  {
    FileCache cache(path);
    EXPECT_TRUE(cache.writable());
    cache.store("a", a);
    cache.store("b", a);
  }
  {  // simulate a write interrupted in the middle of a record
    std::ofstream out(path, std::ios::app);
    out << "fgs-cache-1\tc\t1\t0\t2\t1";
  }
  {
    FileCache cache(path);
    EXPECT_EQ(cache.loaded(), 2u);
    EXPECT_EQ(cache.discarded(), 1u);
    EXPECT_TRUE(cache.find("a"));
    EXPECT_FALSE(cache.find("c"));
    cache.store("d", a);
  }
  FileCache cache(path);
  EXPECT_EQ(cache.loaded(), 3u);
  EXPECT_EQ(cache.discarded(), 0u) << "the torn record was cut off the file, not left in it";
  EXPECT_TRUE(cache.find("d"));
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 3);
  EXPECT_EQ(text.find("\tc\t"), std::string::npos);
}

TEST(Resume, SecondRunEvaluatesNothing) {
  const fs::path path = temp_file("resume.cache");
  std::atomic<long> calls{0};
  const Problem p = fgs::search::testing::two_objective(false, &calls);
  ParetoResult first, second;
  {
    FileCache cache(path);
    first = pareto_front(p, {0, 1}, small_sweep(), &cache);
  }
  const long fresh = calls.load();
  EXPECT_EQ(first.evaluations, fresh);
  EXPECT_GT(fresh, 50);
  {
    FileCache cache(path);
    EXPECT_EQ(cache.loaded(), static_cast<std::size_t>(fresh));
    second = pareto_front(p, {0, 1}, small_sweep(), &cache);
  }
  EXPECT_EQ(calls.load(), fresh);  // nothing re-evaluated
  EXPECT_EQ(second.evaluations, 0);
  EXPECT_EQ(second.archive, first.archive);
  EXPECT_EQ(second.hypervolume, first.hypervolume);
}

TEST(Resume, InterruptedRunRestartsWithoutReevaluating) {
  const fs::path path = temp_file("interrupt.cache");
  std::atomic<long> calls{0};
  const Problem reference = fgs::search::testing::two_objective(false);
  const ParetoResult full = pareto_front(reference, {0, 1}, small_sweep());

  Problem p = fgs::search::testing::two_objective(false, &calls);
  auto inner = p.evaluate;
  const long interrupt_at = full.evaluations / 2;
  p.evaluate = [inner, &calls, interrupt_at](std::span<const double> x) {
    if (calls.load() >= interrupt_at) throw std::runtime_error("killed");
    return inner(x);
  };
  {
    FileCache cache(path);
    EXPECT_THROW(pareto_front(p, {0, 1}, small_sweep(), &cache), std::runtime_error);
  }
  EXPECT_EQ(calls.load(), interrupt_at);
  calls = 0;
  Problem resumed = fgs::search::testing::two_objective(false, &calls);
  FileCache cache(path);
  const ParetoResult rest = pareto_front(resumed, {0, 1}, small_sweep(), &cache);
  EXPECT_EQ(calls.load(), full.evaluations - interrupt_at);
  EXPECT_EQ(rest.archive, full.archive);
  EXPECT_EQ(rest.hypervolume, full.hypervolume);
}
