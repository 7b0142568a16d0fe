// cli::Progress: the numbers it shows (count, percentage, ETA), plain lines off a terminal, a bar
// redrawn in place on one, silence with --quiet.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <sstream>
#include <thread>
#include <vector>

#include "cli/progress.hpp"

using fgs::cli::Progress;

namespace {
/// Everything written to std::cerr while `f` runs.
template <class F>
std::string captured(F f) {
  std::ostringstream out;
  std::streambuf* old = std::cerr.rdbuf(out.rdbuf());
  f();
  std::cerr.rdbuf(old);
  return out.str();
}
int count(const std::string& s, const std::string& what) {
  int n = 0;
  for (auto at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}
}  // namespace

TEST(Progress, DurationsAndEta) {
  EXPECT_EQ(fgs::cli::format_duration(42.4), "42 s");
  EXPECT_EQ(fgs::cli::format_duration(65), "1 min 05 s");
  EXPECT_EQ(fgs::cli::format_duration(3720), "1 h 02 min");
  EXPECT_EQ(fgs::cli::format_duration(-1), "?");
  EXPECT_DOUBLE_EQ(fgs::cli::eta_seconds(2, 10, 8), 40);
  EXPECT_TRUE(std::isnan(fgs::cli::eta_seconds(0, 10, 8)));
}

TEST(Progress, PlainLinesOffATerminal) {
  const std::string out = captured([] {
    Progress p(false, false, "evaluate tiny", 10, "days", false);
    for (int d = 1; d <= 10; ++d) p.update(d, "day " + std::to_string(d) + "/10");
    p.message("evaluate tiny: done");
  });
  EXPECT_EQ(count(out, "\n"), 11);
  EXPECT_EQ(out.find('\r'), std::string::npos);
  EXPECT_NE(out.find("evaluate tiny: day 3/10  [3/10 days, 30 %, elapsed "), std::string::npos) << out;
  EXPECT_NE(out.find("[10/10 days, 100 %"), std::string::npos) << out;
  EXPECT_EQ(count(out, ", ETA "), 10);
  EXPECT_NE(out.find("evaluate tiny: done\n"), std::string::npos);
}

TEST(Progress, BarOnATerminalAndTheBudgetAsAnUpperBound) {
  const std::string out = captured([] {
    Progress p(false, true, "pareto study", 40, "evaluations", true);
    p.advance(20);
    p.note("sub-problems 3/20");
    p.advance(20);  // reaching the total always redraws
    p.finish();
  });
  EXPECT_NE(out.find("\r\033[K"), std::string::npos);
  EXPECT_NE(out.find("pareto study [############............] 20/<=40 evaluations, 50 %"), std::string::npos) << out;
  EXPECT_NE(out.find("[########################] 40/<=40 evaluations, 100 %"), std::string::npos) << out;
  EXPECT_NE(out.find("ETA <= "), std::string::npos);
  EXPECT_EQ(out.find('\n'), std::string::npos);  // the bar never scrolls
}

TEST(Progress, QuietIsSilentAndCountsAreThreadSafe) {
  const std::string out = captured([] {
    Progress p(true, false, "search", 400, "evaluations", true);
    std::vector<std::thread> workers;
    for (int t = 0; t < 4; ++t)
      workers.emplace_back([&p] {
        for (int i = 0; i < 100; ++i) p.advance(1, true);
      });
    for (auto& w : workers) w.join();
    p.message("not shown");
    EXPECT_NE(p.status().find("400/<=400 evaluations"), std::string::npos) << p.status();
  });
  EXPECT_EQ(out, "");
}

TEST(Progress, UnknownTotalShowsACountWithoutEta) {
  Progress p(true, false, "pareto at the final fidelity", 0, "evaluations", false);
  p.advance(3);
  EXPECT_NE(p.status().find("3 evaluations, elapsed "), std::string::npos) << p.status();
  EXPECT_EQ(p.status().find("ETA"), std::string::npos);
}
