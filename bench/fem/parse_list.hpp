#pragma once
// Comma-separated numbers of a bench option ("1.0,0.5"), shared by the bench/fem drivers.
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

namespace fgs::bench {

inline std::vector<double> parse_list(const char* s) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(std::atof(item.c_str()));
  return v;
}

}  // namespace fgs::bench
