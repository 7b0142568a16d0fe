#pragma once
/// The result of evaluating one design: what objectives (objectives/) and the search read.
#include <string>
#include <vector>

namespace fgs::evaluate {

/// One design evaluated at one fidelity and seed. Percent values are of the scaffold's pore volume.
struct Evaluation {
  bool feasible = true;              ///< false: the design could not be closed or built
  std::string infeasible_reason;     ///< the limiting rule when infeasible
  int horizon_days = 0;              ///< days simulated
  std::vector<double> ingrowth_percent;  ///< mature bone, per day 0..horizon (size horizon+1)
  std::vector<double> immature_percent;  ///< immature bone, per day 0..horizon
  double peak_von_mises_MPa = 0;     ///< max over scaffold elements at day 0
  double p99_von_mises_MPa = 0;      ///< 99th volume percentile of scaffold von Mises, day 0
  double p999_von_mises_MPa = 0;     ///< 99.9th volume percentile, day 0
  double porosity_target = 0.45;     ///< void fraction asked for
  double porosity_model = 0;         ///< smooth-model porosity after the Ceres closure
  double porosity_voxel = 0;         ///< voxel-counted porosity
  double wall_time_s = 0;
};

}  // namespace fgs::evaluate
