#pragma once
/// The scaffold's von Mises stress summarised: peak, volume-weighted high percentiles, where the peak
/// sits. Peaks on a voxel (stair-step) surface depend on the mesh; the percentiles are the mesh-robust
/// figures.
#include <array>
#include <cstddef>
#include <span>
#include <string>

#include "core/grid.hpp"

namespace fgs::defect {

/// Summary of the scaffold's von Mises stress.
struct StressReport {
  std::size_t scaffold_elements = 0;  ///< elements with scaffold fraction > 0
  double scaffold_volume_mm3 = 0.0;   ///< sum of fraction * element volume
  double max_MPa = 0.0;               ///< maximum over scaffold elements
  double p99_MPa = 0.0;               ///< 99th percentile by scaffold volume
  double p999_MPa = 0.0;              ///< 99.9th percentile by scaffold volume
  std::array<double, 3> peak_mm{0, 0, 0};  ///< centre of the peak element [mm]
  std::array<int, 3> peak_element{0, 0, 0};
  std::string quadrant;  ///< side of the bone axis (x = y = 0) holding the peak, e.g. "+x+y"
};

/// Volume-weighted percentile: the smallest value v such that the weight of values <= v is at least
/// q * total weight (q in [0, 1]). Weights >= 0; 0 if the total weight is 0.
double weighted_percentile(std::span<const float> values, std::span<const float> weights, double q);

/// Report over the elements of `grid` with scaffold_fraction > 0 (both arrays grid.size(), x fastest;
/// von Mises in MPa). Percentiles weight each element by fraction * volume. An empty scaffold gives a
/// report with zero elements.
StressReport scaffold_stress_report(const core::Grid3& grid, std::span<const float> von_mises_MPa,
                                    std::span<const float> scaffold_fraction);

}  // namespace fgs::defect
