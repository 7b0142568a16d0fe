#include <gtest/gtest.h>

#include <cmath>

#include "io/csv.hpp"

TEST(Csv, RoundTripsNumbersAndQuotesStrings) {
  fgs::io::CsvWriter w({"day", "ingrowth", "note"});
  const double third = 1.0 / 3.0, tiny = 1.234567890123e-300;
  w.add_row({std::int64_t(3), third, std::string("a, \"b\"")});
  w.add_row({std::int64_t(-4), tiny, std::string("line\nbreak")});
  w.add_row({std::int64_t(5), std::nan(""), std::string("")});
  EXPECT_EQ(w.rows(), 3u);
  EXPECT_THROW(w.add_row({1.0}), std::invalid_argument);
  const auto rows = fgs::io::parse_csv(w.str());
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"day", "ingrowth", "note"}));
  EXPECT_EQ(rows[1][0], "3");
  EXPECT_EQ(std::stod(rows[1][1]), third);
  EXPECT_EQ(rows[1][2], "a, \"b\"");
  EXPECT_EQ(std::stod(rows[2][1]), tiny);
  EXPECT_EQ(rows[2][2], "line\nbreak");
  EXPECT_EQ(rows[3][1], "nan");
  EXPECT_EQ(rows[3][2], "");
  EXPECT_EQ(fgs::io::csv_format(0.1), "0.1");
}
