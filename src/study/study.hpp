#pragma once
/// A design study as data: a design family (a base design and the design keys it searches), a defect,
/// objectives and constraints by name, the fidelities, the search settings and reference designs.
/// Filled by io::load_study from a study file; every default a study file may omit is set here.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "defect/defect_spec.hpp"
#include "evaluate/evaluator.hpp"
#include "evaluate/model_version.hpp"
#include "geometry/design.hpp"
#include "search/bayes.hpp"
#include "search/optimise.hpp"
#include "search/pareto.hpp"

namespace fgs::study {

struct Variable {
  std::string key;  ///< design key, e.g. "profile.axial.pore_start_mm" or "profile.axial.pore_mm[1]"
  double lower = 0, upper = 1;  ///< bounds in the key's unit
};

struct Constraint {
  std::string name;                 ///< registered objective
  std::optional<double> max, min;   ///< value <= max, value >= min (the objective's unit)
};

/// One fidelity of a study: the evaluator's settings and the seeds its objectives are averaged over.
struct Fidelity {
  evaluate::Fidelity fidelity;        ///< fidelity.seed is ignored: seeds below
  std::vector<std::uint64_t> seeds{1};  ///< 1 to kMaxSeeds replicates, each <= core::kMaxSeed
  static constexpr std::size_t kMaxSeeds = 64;
  /// The first rule the seeds break, if any (key "seeds"); the evaluator's settings are
  /// fidelity.validate()'s.
  core::Violation seeds_violation() const;
};

struct Reference {
  std::string label;
  std::filesystem::path path;
  geometry::Design design;
};

/// Search settings of a study that does not set them (the one place of the study defaults). A coupled
/// evaluation costs seconds to minutes, so a study's budget is smaller and its tolerances coarser
/// than search::SearchOptions' generic defaults.
search::SearchOptions default_search_options();
/// Pareto settings of a study that does not set them: fewer sub-problems, chains and evaluations than
/// search::ParetoOptions' generic defaults, otherwise the study's `search` settings; the
/// Latin-hypercube start is ParetoOptions' automatic size, seeded by search.seed.
search::ParetoOptions default_pareto_options(const search::SearchOptions& search);

/// How a Pareto study searches: a sweep of scalarised sub-problems (search::pareto_front, the
/// [pareto] method epsilon | tchebycheff | weighted_sum) or Bayesian optimisation with Gaussian-process
/// surrogates (search::bayes_front, method "bayes", settings in the [bayes] table).
enum class FrontMethod { kSweep, kBayes };

struct Study {
  std::string name, description;
  std::filesystem::path file;         ///< the study file
  std::filesystem::path defect_path;  ///< resolved against the study file's folder
  defect::DefectSpec defect;          ///< the defect file's content (part of every cache key)
  /// Model version carried by every cache key (evaluate::kModelVersion; a field so tests can vary it).
  std::string model_version = evaluate::kModelVersion;
  std::filesystem::path base_path;
  geometry::Design base;              ///< base design with the study's overrides applied
  int closure_panels = 64;            ///< quadrature panels of the porosity closure per candidate
  std::vector<Variable> variables;
  std::vector<std::string> objectives;  ///< one or two registered objectives, study order
  std::vector<Constraint> constraints;
  Fidelity fidelity;
  std::optional<Fidelity> final_fidelity;  ///< the front (or best design) re-evaluated there
  search::SearchOptions search = default_search_options();
  FrontMethod front_method = FrontMethod::kSweep;
  search::ParetoOptions pareto = default_pareto_options(default_search_options());
  /// Settings of the "bayes" method (search::BayesOptions' defaults; seed and reference point come
  /// from [search] seed and [pareto] reference).
  search::BayesOptions bayes;
  std::vector<Reference> references;
};

/// Design keys a study variable may name ("profile.axial.pore_mm[i]" stands for every index).
std::vector<std::string> design_keys();
/// Empty if `key` may be a study variable of `base`, else the rule it breaks (unknown key, a key the
/// base design's family or shape does not use, or the closure variable, which the closure solves).
std::string variable_key_rule(const geometry::Design& base, const std::string& key);
/// The design key the base design's closure variable solves.
std::string closure_key(const geometry::Design& design);
/// The value of the closure variable in `design`.
double closure_value(const geometry::Design& design);
/// The base design with x (one value per study variable) applied.
geometry::Design apply_variables(const Study& study, std::span<const double> x);
/// The study with each fidelity's n seeds replaced by first, first + 1, ..., first + n - 1 (what
/// --seed means in every subcommand: the first ABM seed, the next ones counted up from it).
Study with_seeds_from(Study study, std::uint64_t first);
/// The study variables' values in `design` (e.g. the base design as a start point).
std::vector<double> variable_values(const Study& study, const geometry::Design& design);
/// Empty if `name` is a registered objective, else the rule naming the registered ones.
std::string objective_rule(const std::string& name);
/// The rule `closure_panels` breaks as porosity::ClosureOptions::panels, if any (its owner).
core::Violation closure_panels_violation(int panels);
/// Empty if the fidelity's lattice matches the defect's, else the rule (the FE grid is built from the
/// defect's lattice).
std::string lattice_rule(const Fidelity& fidelity, const defect::DefectSpec& defect);

}  // namespace fgs::study
