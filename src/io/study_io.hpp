#pragma once
/// Study files (TOML, schema_version = 1, strict) in, a study's run folder out. The study model and
/// its defaults are study::Study's; running a study is study::run_study's.
///
///   schema_version = 1
///   name = "femur_axial"           description = "..." (optional)
///   defect = "../defects/femur.toml"          (path relative to the study file)
///   [design]      base = "../axial_uniform.toml" (design file; its closure variable is solved for
///                 every candidate), family = uniform | axial | radial | axial_radial (optional
///                 override), axial_shape / radial_shape (optional overrides), target_porosity,
///                 closure_panels (quadrature panels of the closure, 64)
///   [[variables]] key = design key (see study::design_keys()), lower, upper
///   [[objectives]] name = registered objective (objectives/); search uses the first, pareto two
///   [[constraints]] name = registered objective, max and/or min
///   [fidelity]    horizon_days, fe_element_mm, lattice_mm, stress_element_mm (day-0 stress mesh,
///                 default fe_element_mm), fe_update_every_days,
///                 first_fe_update_day, stimulus, stimulus_between_updates (hold / extrapolate),
///                 fe_update_tolerance (adaptive FE interval; 0: off), fe_update_max_days,
///                 seeds = [..] (objectives are means over seeds)
///   [fidelity.final]  the same keys: the front is re-evaluated there (multi-fidelity; optional)
///   [search]      algorithm, local, max_evaluations, xtol_rel, initial_step, restarts, seed
///   [pareto]      method = epsilon | tchebycheff | weighted_sum, subproblems, chains, augmentation,
///                 anchor_evaluations, subproblem_evaluations, algorithm, anchor_tolerance,
///                 reference = [1.1, 1.1], initial_samples (Latin-hypercube start, seeded by [search]
///                 seed; default 2 * variables + 1, 0: none); method = "bayes": Gaussian-process
///                 search (search::bayes_front) with the settings of
///   [bayes]       max_evaluations, initial_samples, batch_size, acquisition = ehvi | parego,
///                 candidates, restarts, gp_starts, noise_floor (search::BayesOptions)
///   [[reference]] label, design (design file): marked on the front plot, evaluated like candidates
/// Defaults of omitted keys: study::default_search_options() and study::default_pareto_options().
#include <filesystem>
#include <functional>
#include <string>

#include "study/run.hpp"
#include "study/study.hpp"

namespace fgs::io {

/// Read and check a study file and the defect and design files it names (unknown keys, unknown
/// objective names, bad bounds, a search variable that is also the closure variable ... throw one
/// core::InputError).
study::Study load_study(const std::string& path);
/// The same from text; relative paths resolve against `base_dir`.
study::Study parse_study(const std::string& text, const std::string& name,
                         const std::filesystem::path& base_dir);

struct StudyRunFolder {
  std::filesystem::path out_dir;     ///< the run folder (staged, committed when complete)
  std::filesystem::path cache_path;  ///< the evaluation cache the run used (recorded in summary.json)
  std::string subcommand = "pareto";
  int threads = 0;
  /// Called with the staged folder after its last file is written, just before it is committed
  /// (the commands write report.html there); an exception leaves no run folder.
  std::function<void(const std::filesystem::path& staged_dir)> before_commit{};
};

/// Write the run folder of `result`: history.csv, pareto.csv (Pareto runs) or best.csv, front.svg /
/// .png / .pdf (two objectives), designs/front_NN.toml or designs/best_00.toml, summary.json,
/// manifest.json.
void write_study_run(const study::Study& study, const study::StudyResult& result,
                     const StudyRunFolder& folder);

}  // namespace fgs::io
