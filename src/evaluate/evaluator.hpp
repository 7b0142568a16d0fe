#pragma once
/// Evaluating one design: porosity closure, the plated-defect model, day-0 stress, and the coupled
/// FE + agent-based regeneration loop up to the fidelity's horizon.
#include <cstdint>
#include <functional>
#include <string>

#include "core/violation.hpp"

#include "evaluate/evaluation.hpp"

namespace fgs::geometry {
struct Design;
}
namespace fgs::defect {
struct DefectSpec;
}

namespace fgs::evaluate {

/// Which FE model gives the stimulus each update day.
enum class StimulusModel {
  /// Biot poroelastic solve over the load ramp: octahedral shear strain and fluid velocity (the
  /// paper's model; ~5-12 s an update at 1 mm elements on 2 cores).
  kPoroelastic,
  /// Linear elastic solve with the drained tissue properties: octahedral shear strain only (v = 0),
  /// ~1 s an update. Cheaper but not the same model: inside the pores the tissue drains at the pore
  /// scale, the fluid term is large, and the drained stimulus puts most pore elements in the
  /// resorption band (README, "Stimulus"). A quick search fidelity, not a substitute for the paper's.
  kElasticDrained,
};

/// The stimulus the cells act on between two FE updates.
enum class StimulusBetweenUpdates {
  kHold,         ///< the last update's S, unchanged (the group's public code)
  /// S extrapolated per element along the line through the last two updates (clamped at 0); the
  /// last update's S until there are two.
  kExtrapolate,
};

/// How expensive an evaluation is. Search calls the reduced horizon hundreds of times.
struct Fidelity {
  int horizon_days = 150;        ///< days simulated (0: day-0 stress only)
  double fe_element_mm = 1.0;    ///< FE element edge [mm] of the day loop; a multiple of lattice_mm
  double lattice_mm = 0.1;       ///< ABM lattice spacing [mm]
  /// Element edge of the day-0 stress analysis [mm] (0: fe_element_mm). The stress percentiles
  /// converge with the mesh only from about 0.5 mm (results/paper/README.md), while the day loop's
  /// stimulus is affordable at 1 mm; one elastic solve at 0.5 mm costs seconds.
  double stress_element_mm = 0.0;
  int fe_update_every_days = 3;  ///< FE re-solved every N days ...
  int first_fe_update_day = 6;   ///< ... from this day on
  /// S on the days between. The paper solves the FE model every iteration (day); the public code
  /// every 3rd day, holding S, which lags the stimulus behind the tissue. Against an update every
  /// day, on the six paper designs: holding S every 3 days puts day-60 ingrowth up to 0.90 points
  /// high (axial Type 2; mean |difference| 0.26), extrapolating it up to 0.26 (mean 0.07); at day
  /// 150, 0.04-1.08 (mean 0.52) against 0.07-1.28 (mean 0.37; radial uniform 1.28 low), at the same
  /// cost (results/paper/README.md, "The stimulus between FE updates").
  StimulusBetweenUpdates between_updates = StimulusBetweenUpdates::kExtrapolate;
  /// Adaptive FE interval (0: off, every fe_update_every_days). Each update measures the band error
  /// of the days before it: the fraction of pore sites whose stimulus band differs between the new S
  /// and the S the rule above gave the cells (evaluate::band_error). The next interval is the last
  /// one scaled to bring that error to this tolerance (evaluate::next_fe_interval), in
  /// [1, fe_update_max_days]; the first interval is fe_update_every_days. At 0.01 (at most 9 days)
  /// the six paper designs to day 150 take 25-49 updates instead of 49 and stay within 0.22 points
  /// of the 3-day default at days 60 and 150 (MINRES tolerance 1e-5; results/paper/README.md,
  /// "Fewer FE updates"). Off by default: axial Type 2 saves nothing.
  double fe_update_tolerance = 0.0;
  int fe_update_max_days = 9;    ///< longest adaptive interval [days]
  std::uint64_t seed = 1;        ///< ABM random seed
  StimulusModel stimulus = StimulusModel::kPoroelastic;  ///< FE model of the mechanical stimulus

  static constexpr int kMaxHorizonDays = 2000;
  /// The first rule broken (the one owner of these ranges): horizon in [0, kMaxHorizonDays],
  /// lattice_mm > 0, fe_element_mm >= lattice_mm, stress_element_mm 0 or >= lattice_mm, FE updates
  /// every >= 1 day from day >= 1, fe_update_tolerance in [0, 1), fe_update_max_days >=
  /// fe_update_every_days. That the
  /// element tiles a defect's lattice is defect::element_factor's rule.
  core::Violation validate() const;
  /// The element edge of the day-0 stress analysis [mm].
  double stress_mm() const { return stress_element_mm > 0 ? stress_element_mm : fe_element_mm; }
};

/// "poroelastic" or "elastic" (the names study files and the command line use).
const char* to_string(StimulusModel model);
/// "hold" or "extrapolate" (the names study files and the command line use).
const char* to_string(StimulusBetweenUpdates rule);

/// Progress callback: one human-readable line (day, ingrowth so far, time left).
using ProgressFn = std::function<void(const std::string&)>;

}  // namespace fgs::evaluate
