#pragma once
/// The coupled FE + agent-based regeneration run: one iteration a day. Each FE update day the tissue
/// of the lattice (10-day moving average of its rule-of-mixtures properties) becomes a poroelastic FE
/// problem whose octahedral shear strain and fluid velocity give the stimulus S per element; the
/// cells act on S, held or extrapolated until the next update (Fidelity::between_updates); their
/// matrix changes the properties.
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "abm/options.hpp"
#include "abm/regeneration_model.hpp"
#include "evaluate/evaluation.hpp"
#include "evaluate/evaluator.hpp"
#include "evaluate/regional.hpp"
#include "defect/materials.hpp"
#include "evaluate/scaffold_case.hpp"
#include "fem/elastic_solver.hpp"
#include "fem/poroelastic.hpp"

namespace fgs::evaluate {

/// Everything an evaluation can be tuned by beyond its fidelity; defaults are the documented model.
struct RegenerationOptions {
  Fidelity fidelity;
  abm::AbmOptions abm;                ///< rates and rule options (abm.seed is set from fidelity.seed)
  /// Strain / velocity definitions, linear solver, time scheme. The ramp's steps are BDF2 (graded so
  /// that they share one matrix, fem::ramp_step_ends). On four recorded updates of the 1 mm defect
  /// model, the two backward-Euler steps used before put 3.4 % of the pore elements in another
  /// stimulus band than a 16-step BDF2 ramp, two BDF2 steps 1.5 %, for 3 % more MINRES iterations;
  /// axial Type 2's day-60 ingrowth was 0.95 points above an 8-step BDF2 run with backward Euler and
  /// is 0.15 below it with BDF2 (results/paper/README.md, "Time discretisation of the load ramp").
  fem::PoroelasticOptions poro = [] {
    fem::PoroelasticOptions o;
    o.time_scheme = fem::PoroTimeScheme::kBdf2;
    return o;
  }();
  fem::PoroelasticReuse poro_reuse;   ///< what one FE update's solve carries to the next
  fem::SolverOptions elastic;         ///< day-0 stress solve and the elastic stimulus solves
  RegionalOptions regional;           ///< bins of the regional ingrowth records (RegenerationRun::regional)
  int moving_average_days = 10;       ///< matrix maturation: properties averaged over this many days
  double ramp_time_s = 1.0;           ///< load ramp of each poroelastic solve [s]
  int ramp_steps = 2;                 ///< time steps over the ramp (poro.time_scheme)
  std::vector<int> snapshot_days;     ///< days whose x–z and y–z tissue sections are kept
  /// Called with each poroelastic FE update's problem (day, problem) before it is solved, for solver
  /// studies on the loop's real sequence of problems (bench/fem/bench_poro_updates); empty: not called.
  std::function<void(int, const fem::PoroelasticProblem&)> on_poroelastic_problem;
  /// The first rule broken, if any (keys: the member names, nested ones dotted: "poro.max_iterations").
  core::Violation validate() const;
};

/// The stimulus of a day between FE updates under StimulusBetweenUpdates::kExtrapolate, per element:
/// last + w (last - before), at least 0 (S is a sum of magnitudes), with w the days since the last
/// update over the days between the last two.
void extrapolate_stimulus(const std::vector<float>& last, const std::vector<float>& before, float w,
                          std::vector<float>& out);

/// Fidelity::fe_update_tolerance's error measure: the fraction of pore sites whose stimulus band
/// (abm::phenotype_for) differs between `predicted` and `actual`, each element weighted by its
/// pore-site fraction (0 where no element holds pore sites).
double band_error(const std::vector<float>& predicted, const std::vector<float>& actual,
                  const std::vector<float>& pore_fraction);

/// The days to the next FE update under Fidelity::fe_update_tolerance, after an interval of
/// `last_days` that left `error` (band_error) against `tolerance`. The error of a stimulus
/// extrapolated along two updates grows as the interval squared (order 2), of a held one linearly
/// (order 1), so the interval is scaled by (tolerance / error)^(1/order); by at most 2 up (the
/// usual step-size control bound: one quiet interval says little about the next), floored to whole
/// days, in [1, max_days].
int next_fe_interval(int last_days, double error, double tolerance, int order, int max_days);

/// Section planes of the tissue maps: x–z (normal y) and y–z (normal x).
enum class SectionPlane : std::uint8_t { kXZ = 0, kYZ = 1 };

/// One kept section of the lattice, parallel to the axis, through a row of pore centres: codes per
/// site (row 0 = top = largest z; columns along +x for x–z, +y for y–z), see map_codes().
struct TissueSnapshot {
  int day = 0;
  SectionPlane plane = SectionPlane::kXZ;
  double offset_mm = 0;  ///< the plane's coordinate (y for x–z, x for y–z) at the sites' centres
  int width = 0, height = 0;
  std::vector<std::uint8_t> codes;
};

/// Code of a section site for the tissue maps: 0 empty, 1 scaffold, 2 bone (cortical), 3 MSC,
/// 4 mature osteoblast, 5 immature osteoblast, 6 chondrocyte, 7 fibroblast, 8 outside the model,
/// 9 plate / screw, 10 marrow (empty).
inline constexpr int kNumMapCodes = 11;

/// Daily record.
struct DayRecord {
  int day = 0;
  double ingrowth_percent = 0, immature_percent = 0;
  std::array<std::size_t, 6> cells{};      ///< per abm::Cell
  std::array<double, 5> scaffold_tissue{}; ///< per abm::Tissue, fraction of pore sites
  bool fe_update = false;
  double peak_von_mises_MPa = 0, p99_von_mises_MPa = 0;  ///< scaffold, at FE updates (else 0)
  double mean_stimulus_pores = 0;          ///< mean S over elements with pore sites (FE updates)
  /// Fraction of the elements with pore sites in each stimulus band (abm::Phenotype order:
  /// resorption, mature bone, immature bone, cartilage, fibrous), at FE updates.
  std::array<double, 5> pore_band_fractions{};
  /// band_error of the S the between-updates rule would have given the cells today against this
  /// update's (FE updates after the first; else 0).
  double band_error = 0;
};

struct RegenerationRun {
  /// kConverged: every FE solve converged and the run reached the horizon. kNotConverged: the day
  /// loop stopped at a solve that did not converge (an expected failure of some designs, not an
  /// exception): `failure` says which, `days` ends the day before, evaluation.feasible is false.
  core::SolveStatus status = core::SolveStatus::kConverged;
  std::string failure;
  Evaluation evaluation;
  std::vector<DayRecord> days;              ///< day 0..horizon
  std::vector<TissueSnapshot> snapshots;
  RegionalSeries regional;                  ///< ingrowth by region, day 0..horizon (evaluate/regional.hpp)
  abm::SeedSummary seeded;                  ///< the initial MSCs by source (the defect's [cells])
  double fe_s = 0, abm_s = 0, setup_s = 0;  ///< wall time split [s]
  int fe_solves = 0;
  std::size_t fe_unknowns = 0;
};

/// What the day loop carries from one day to the next: a checkpoint. Restoring it and running on gives
/// the same numbers as an uninterrupted run (the cells' random streams depend on seed and day only).
struct RegenerationState {
  int day = 0;                                      ///< last completed day
  std::vector<std::uint8_t> cells;                  ///< abm::RegenerationModel::save_state()
  std::vector<defect::ElementProperties> history;   ///< moving-average window, oldest first
  std::vector<float> stimulus;                      ///< per element (empty before the first update)
  std::vector<float> previous_stimulus;             ///< of the update before (kExtrapolate; else empty)
  int stimulus_day = 0, previous_stimulus_day = 0;  ///< the two updates' days
  int next_fe_day = 0;                              ///< day of the next FE update
  std::vector<double> last_displacement_mm;         ///< warm start of the next FE solve
  std::vector<double> last_pressure_MPa;            ///< ... and its pore pressure (poroelastic; per element)
  bool have_last = false;
  RegenerationRun run;                              ///< records up to `day`
};

/// Checkpointing of a run: `save` is called after every `every_days`-th day (0: never); `resume`, if
/// given, continues from that state (its day must not exceed the horizon).
struct CheckpointHooks {
  int every_days = 0;
  std::function<void(const RegenerationState&)> save;
  const RegenerationState* resume = nullptr;
  /// Days whose whole lattice is handed to `lattice` (cells per site, abm::Cell values) after the day.
  std::vector<int> lattice_days;
  std::function<void(int day, const std::vector<std::uint8_t>& cells)> lattice;
  /// Polled after each completed day before the horizon: true stops the run there, the state saved
  /// through `save` (when given), by throwing core::Interrupted.
  std::function<bool()> should_stop;
};

/// The rule-of-mixtures element properties (defect::block_average) of the lattice with the cells'
/// tissue in cell space and the labels' materials elsewhere, kept up to date day by day: update()
/// re-averages only the elements whose tissue the last step changed, with the same numbers as a full
/// average. Keeps a reference to `model`.
class TissueProperties {
 public:
  /// model: the defect model the cells live in; fe_factor: lattice sites per element edge.
  TissueProperties(const defect::DefectModel& model, int fe_factor);
  /// Full average of the cells' current tissue.
  const defect::ElementProperties& reset(const abm::RegenerationModel& cells);
  /// After one cells.step() since the last reset() or update(): the changed elements re-averaged
  /// (a full average if there was no reset()).
  const defect::ElementProperties& update(const abm::RegenerationModel& cells);
  const defect::ElementProperties& current() const { return current_; }

 private:
  const defect::DefectModel* model_;
  int k_;
  std::vector<defect::SiteMaterial> table_;
  defect::ElementProperties current_;
};

/// Run the coupled model on a built case. The case must be feasible.
RegenerationRun run_regeneration(const ScaffoldCase& c, const RegenerationOptions& options,
                                 const ProgressFn& progress = {}, const CheckpointHooks& checkpoints = {});

}  // namespace fgs::evaluate
