#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "core/format.hpp"

using fgs::core::format_number;

TEST(FormatNumber, ShortestTextThatReadsBackExactly) {
  EXPECT_EQ(format_number(0.1), "0.1");
  EXPECT_EQ(format_number(45), "45");
  EXPECT_EQ(format_number(-2.5e-8), "-2.5e-08");
  EXPECT_EQ(format_number(std::numeric_limits<double>::infinity()), "inf");
  for (double v : {1.0 / 3.0, 0.45 + 1e-15, 1372.0 * 0.7, 6.02214076e23}) EXPECT_EQ(std::stod(format_number(v)), v);
}
