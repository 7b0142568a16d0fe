#include "defect/stress_report.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <vector>

namespace fgs::defect {

double weighted_percentile(std::span<const float> values, std::span<const float> weights, double q) {
  if (values.size() != weights.size()) throw std::invalid_argument("weighted_percentile: sizes differ");
  std::vector<std::size_t> order;
  double total = 0;
  for (std::size_t i = 0; i < values.size(); ++i)
    if (weights[i] > 0) {
      order.push_back(i);
      total += weights[i];
    }
  if (total <= 0) return 0.0;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return values[a] < values[b] || (values[a] == values[b] && a < b);
  });
  const double target = std::clamp(q, 0.0, 1.0) * total;
  double acc = 0;
  for (std::size_t i : order) {
    acc += weights[i];
    if (acc >= target * (1 - 1e-12)) return values[i];
  }
  return values[order.back()];
}

StressReport scaffold_stress_report(const core::Grid3& grid, std::span<const float> vm,
                                    std::span<const float> frac) {
  if (vm.size() != grid.size() || frac.size() != grid.size())
    throw std::invalid_argument("scaffold_stress_report: arrays must have grid.size() entries");
  StressReport r;
  std::vector<float> v, w;
  std::size_t peak = grid.size();
  const double vol = grid.cell_volume();
  for (std::size_t e = 0; e < grid.size(); ++e) {
    if (!(frac[e] > 0)) continue;
    ++r.scaffold_elements;
    r.scaffold_volume_mm3 += frac[e] * vol;
    v.push_back(vm[e]);
    w.push_back(float(frac[e] * vol));
    if (peak == grid.size() || vm[e] > vm[peak]) peak = e;
  }
  if (peak == grid.size()) return r;
  r.max_MPa = vm[peak];
  r.p99_MPa = weighted_percentile(v, w, 0.99);
  r.p999_MPa = weighted_percentile(v, w, 0.999);
  const int i = int(peak % std::size_t(grid.nx));
  const int j = int((peak / std::size_t(grid.nx)) % std::size_t(grid.ny));
  const int k = int(peak / (std::size_t(grid.nx) * std::size_t(grid.ny)));
  r.peak_element = {i, j, k};
  r.peak_mm = grid.center(i, j, k);
  r.quadrant = std::string(r.peak_mm[0] >= 0 ? "+x" : "-x") + (r.peak_mm[1] >= 0 ? "+y" : "-y");
  return r;
}

}  // namespace fgs::defect
