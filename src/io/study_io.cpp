#include "io/study_io.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdio>
#include <map>

#include "core/error.hpp"
#include "core/rng.hpp"
#include "io/csv.hpp"
#include "io/defect_io.hpp"
#include "io/design_io.hpp"
#include "plot/line_plot.hpp"
#include "io/run_folder.hpp"
#include "io/strict_toml.hpp"

namespace fgs::io {

namespace fs = std::filesystem;
using geometry::Design;
using geometry::ProfileFamily;

// ---------------------------------------------------------------------------------------------
// Reading
namespace {

template <typename Enum>
Enum enum_from(const StrictTable& t, const std::string& key, const std::vector<std::string>& names) {
  const std::string value = t.string(key, names);
  return static_cast<Enum>(std::find(names.begin(), names.end(), value) - names.begin());
}

/// Throws an options struct's violation `v` (if any) as an error of table `t`. `file_keys` renames
/// members to the table's keys where they differ; a key the table holds shows the file's text (an
/// integer read saturated by int_or would otherwise show the saturated value).
void fail_on(const StrictTable& t, const core::Violation& v,
             const std::map<std::string, std::string>& file_keys = {}) {
  if (v.ok()) return;
  const auto renamed = file_keys.find(v.key);
  const std::string key = renamed != file_keys.end() ? renamed->second : v.key;
  t.refuse(key, v.value, v.rule);
}

/// A seed: a non-negative integer; its upper bound is the options' rule (core::kMaxSeed).
std::uint64_t read_seed(const StrictTable& t, const std::string& key, std::uint64_t fallback) {
  if (!t.has(key)) return fallback;
  const std::int64_t seed = t.integer(key, {0, 1e300});
  return static_cast<std::uint64_t>(seed);
}

/// The fidelity table; its ranges are evaluate::Fidelity::validate's and the element size must tile
/// the study's defect (defect::element_factor).
study::Fidelity read_fidelity(const StrictTable& t, const defect::DefectSpec& defect) {
  study::Fidelity f;
  auto& fd = f.fidelity;
  if (!t.has("horizon_days")) t.fail("horizon_days", "", "is required (an integer)");
  fd.horizon_days = t.int_or("horizon_days", 0);
  fd.fe_element_mm = t.number_or("fe_element_mm", fd.fe_element_mm);
  fd.lattice_mm = t.number_or("lattice_mm", fd.lattice_mm);
  fd.stress_element_mm = t.number_or("stress_element_mm", fd.stress_element_mm);
  fd.fe_update_every_days = t.int_or("fe_update_every_days", fd.fe_update_every_days);
  fd.first_fe_update_day = t.int_or("first_fe_update_day", fd.first_fe_update_day);
  fd.fe_update_tolerance = t.number_or("fe_update_tolerance", fd.fe_update_tolerance);
  fd.fe_update_max_days = t.int_or("fe_update_max_days", fd.fe_update_max_days);
  if (t.has("stimulus"))
    fd.stimulus = enum_from<evaluate::StimulusModel>(t, "stimulus", {"poroelastic", "elastic"});
  if (t.has("stimulus_between_updates"))
    fd.between_updates = enum_from<evaluate::StimulusBetweenUpdates>(t, "stimulus_between_updates", {"hold", "extrapolate"});
  fail_on(t, fd.validate());
  if (auto rule = study::lattice_rule(f, defect); !rule.empty())
    t.fail("lattice_mm", format_number(fd.lattice_mm), rule);
  if (auto e = defect::element_factor(defect, fd.fe_element_mm); e.sites == 0)
    t.fail("fe_element_mm", format_number(fd.fe_element_mm), e.rule);
  if (auto e = defect::element_factor(defect, fd.stress_mm()); e.sites == 0)
    t.fail("stress_element_mm", format_number(fd.stress_element_mm), e.rule);
  if (t.has("seeds")) {
    f.seeds.clear();
    // The type here (non-negative whole numbers, saturated); the count and range are the study's.
    for (double s : t.numbers("seeds", 0, std::numeric_limits<std::size_t>::max(), {0, 1e300})) {
      if (s != std::floor(s)) t.fail("seeds", format_number(s), "must be whole numbers");
      f.seeds.push_back(s >= 1.8e19 ? std::numeric_limits<std::uint64_t>::max() : static_cast<std::uint64_t>(s));
    }
    fail_on(t, f.seeds_violation());
  }
  return f;
}

search::Algorithm read_algorithm(const StrictTable& t, const std::string& key,
                                 search::Algorithm fallback) {
  if (!t.has(key)) return fallback;
  return *search::algorithm_from_name(t.string(key, search::algorithm_names()));
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Reading
study::Study parse_study(const std::string& text, const std::string& name, const fs::path& base_dir) {
  const StrictDocument doc = StrictDocument::from_string(text, name);
  doc.require_schema(1);
  const StrictTable root = doc.root();
  study::Study s;
  s.file = name;
  s.name = root.string("name");
  s.description = root.string_or("description", "");
  s.defect_path = base_dir / root.string("defect");
  try {
    s.defect = load_defect(s.defect_path.string());
  } catch (const core::InputError& e) {
    root.fail("defect", s.defect_path.string(), std::string("a valid defect file (") + e.what() + ")");
  }

  const StrictTable design = root.table("design");
  s.base_path = base_dir / design.string("base");
  try {
    s.base = load_design(s.base_path.string());
  } catch (const core::InputError& e) {
    design.fail("base", s.base_path.string(), std::string("a valid design file (") + e.what() + ")");
  }
  if (design.has("family"))
    s.base.profile.family =
        enum_from<ProfileFamily>(design, "family", geometry::names_profile_family());
  if (design.has("axial_shape"))
    s.base.profile.axial.shape =
        enum_from<geometry::Shape>(design, "axial_shape", geometry::names_shape());
  if (design.has("radial_shape"))
    s.base.profile.radial.shape =
        enum_from<geometry::Shape>(design, "radial_shape", geometry::names_shape());
  s.base.closure.target_porosity = design.number_or("target_porosity", s.base.closure.target_porosity);
  s.closure_panels = design.int_or("closure_panels", s.closure_panels);
  fail_on(design, study::closure_panels_violation(s.closure_panels));
  if (const core::Violation v = geometry::validate(s.base); !v.ok()) {
    if (v.key == "closure.target_porosity")  // the rule is the design's, the key the study's
      design.fail("target_porosity", v.value, v.rule);
    design.fail("base", s.base_path.string(),
                "the design with the study's overrides is valid (" + v.key + ": " + v.value + ": " +
                    v.rule + ")");
  }

  for (const StrictTable& t : root.tables("variables")) {
    study::Variable v;
    v.key = t.string("key");
    if (auto rule = study::variable_key_rule(s.base, v.key); !rule.empty()) t.fail("key", v.key, rule);
    v.lower = t.number("lower");
    v.upper = t.number("upper");
    if (!(v.lower < v.upper)) t.fail("upper", format_number(v.upper), "upper > lower");
    for (const auto& other : s.variables)
      if (other.key == v.key) t.fail("key", v.key, "each design key at most once");
    s.variables.push_back(v);
  }
  if (s.variables.empty()) root.fail("variables", "[]", "at least one [[variables]] table");

  auto check_objective = [](const StrictTable& t, const std::string& key) {
    const std::string value = t.string(key);
    if (auto rule = study::objective_rule(value); !rule.empty()) t.fail(key, value, rule);
    return value;
  };
  for (const StrictTable& t : root.tables("objectives")) s.objectives.push_back(check_objective(t, "name"));
  if (s.objectives.empty()) root.fail("objectives", "[]", "at least one [[objectives]] table");
  if (s.objectives.size() > 2) root.fail("objectives", std::to_string(s.objectives.size()), "one or two");
  if (s.objectives.size() == 2 && s.objectives[0] == s.objectives[1])
    root.fail("objectives", s.objectives[1], "two different objectives");
  for (const StrictTable& t : root.tables("constraints")) {
    study::Constraint c;
    c.name = check_objective(t, "name");
    if (t.has("max")) c.max = t.number("max");
    if (t.has("min")) c.min = t.number("min");
    if (!c.max && !c.min) t.fail("max", "", "a max and/or a min");
    if (c.max && c.min && !(*c.min < *c.max)) t.fail("min", format_number(*c.min), "min < max");
    s.constraints.push_back(c);
  }

  const StrictTable fid = root.table("fidelity");
  s.fidelity = read_fidelity(fid, s.defect);
  if (auto final_table = fid.table_opt("final")) s.final_fidelity = read_fidelity(*final_table, s.defect);

  // Defaults come from study::default_search_options() / default_pareto_options(); a key only
  // overrides its field, and the options' validate() owns every rule (the reader checks types).
  if (auto t = root.table_opt("search")) {
    auto& o = s.search;
    o.algorithm = read_algorithm(*t, "algorithm", o.algorithm);
    o.local = read_algorithm(*t, "local", o.local);
    o.max_evaluations = t->int_or("max_evaluations", o.max_evaluations);
    o.xtol_rel = t->number_or("xtol_rel", o.xtol_rel);
    o.initial_step = t->number_or("initial_step", o.initial_step);
    o.restarts = t->int_or("restarts", o.restarts);
    o.seed = read_seed(*t, "seed", o.seed);
    fail_on(*t, o.validate());
  }
  s.pareto = study::default_pareto_options(s.search);
  if (auto t = root.table_opt("pareto")) {
    auto& p = s.pareto;
    if (t->has("method")) {
      const std::string method = t->string("method", {"epsilon", "tchebycheff", "weighted_sum", "bayes"});
      if (method == "bayes") s.front_method = study::FrontMethod::kBayes;
      else p.method = *search::scalarisation_from_name(method);
    }
    p.subproblems = t->int_or("subproblems", p.subproblems);
    p.chains = t->int_or("chains", p.chains);
    p.augmentation = t->number_or("augmentation", p.augmentation);
    p.anchor_search.max_evaluations = t->int_or("anchor_evaluations", p.anchor_search.max_evaluations);
    p.sweep_search.max_evaluations = t->int_or("subproblem_evaluations", p.sweep_search.max_evaluations);
    const auto algorithm = read_algorithm(*t, "algorithm", s.search.algorithm);
    p.anchor_search.algorithm = p.sweep_search.algorithm = algorithm;
    p.anchor_tolerance = t->number_or("anchor_tolerance", p.anchor_tolerance);
    p.initial_samples = t->int_or("initial_samples", p.initial_samples);
    if (t->has("reference")) {
      const auto r = t->numbers("reference", 2, 2);
      p.reference = {r[0], r[1]};
    }
    fail_on(*t, p.validate(),
            {{"anchor_search.max_evaluations", "anchor_evaluations"},
             {"sweep_search.max_evaluations", "subproblem_evaluations"}});
  }
  s.bayes.seed = s.search.seed;
  s.bayes.reference = s.pareto.reference;
  s.bayes.constraint_tol = s.search.constraint_tol;
  if (auto t = root.table_opt("bayes")) {
    if (s.front_method != study::FrontMethod::kBayes)
      t->fail("", "[bayes]", "a [bayes] table only with [pareto] method = \"bayes\"");
    auto& b = s.bayes;
    b.max_evaluations = t->int_or("max_evaluations", b.max_evaluations);
    b.initial_samples = t->int_or("initial_samples", b.initial_samples);
    b.batch_size = t->int_or("batch_size", b.batch_size);
    if (t->has("acquisition"))
      b.acquisition = *search::acquisition_from_name(t->string("acquisition", {"ehvi", "parego"}));
    b.candidates = t->int_or("candidates", b.candidates);
    b.restarts = t->int_or("restarts", b.restarts);
    b.gp_starts = t->int_or("gp_starts", b.gp_starts);
    b.noise_floor = t->number_or("noise_floor", b.noise_floor);
    fail_on(*t, b.validate());
  }
  for (const StrictTable& t : root.tables("reference")) {
    study::Reference r;
    r.label = t.string("label");
    r.path = base_dir / t.string("design");
    try {
      r.design = load_design(r.path.string());
    } catch (const core::InputError& e) {
      t.fail("design", r.path.string(), std::string("a valid design file (") + e.what() + ")");
    }
    s.references.push_back(std::move(r));
  }
  doc.finish();
  return s;
}

study::Study load_study(const std::string& path) {
  const std::string text = read_file(path);
  study::Study s = parse_study(text, path, fs::path(path).parent_path());
  s.file = path;
  return s;
}


// ---------------------------------------------------------------------------------------------
// Writing
namespace {

nlohmann::json fidelity_json(const study::Fidelity& f) {
  const auto& d = f.fidelity;
  return {{"horizon_days", d.horizon_days},           {"fe_element_mm", d.fe_element_mm},
          {"lattice_mm", d.lattice_mm},               {"stress_element_mm", d.stress_mm()},
          {"fe_update_every_days", d.fe_update_every_days},
          {"first_fe_update_day", d.first_fe_update_day}, {"stimulus", evaluate::to_string(d.stimulus)},
          {"stimulus_between_updates", evaluate::to_string(d.between_updates)},
          {"fe_update_tolerance", d.fe_update_tolerance},
          {"fe_update_max_days", d.fe_update_max_days},
          {"seeds", f.seeds}};
}

nlohmann::json normalisation_json(const search::Normalisation& n) {
  return {{"ideal", {n.ideal[0], n.ideal[1]}}, {"nadir", {n.nadir[0], n.nadir[1]}}};
}

std::string history_csv(const study::Study& s, const study::StudyResult& r) {
  std::vector<std::string> header = {"evaluation", "task"};
  for (const auto& v : s.variables) header.push_back(v.key);
  header.push_back("closure_" + r.closure_key);
  header.push_back("model_porosity");
  for (const auto& label : r.objective_labels) header.push_back(label);
  std::size_t constraint_count = 0;
  for (const auto& c : s.constraints) constraint_count += (c.max ? 1 : 0) + (c.min ? 1 : 0);
  for (std::size_t i = 0; i < constraint_count; ++i) header.push_back("g" + std::to_string(i));
  for (const char* h : {"feasible", "cached", "time_s", "reason"}) header.push_back(h);
  CsvWriter csv(header);
  std::int64_t index = 0;
  for (const auto& p : r.history) {
    std::vector<CsvCell> row = {index++, static_cast<std::int64_t>(p.task)};
    for (double v : p.x) row.push_back(v);
    row.push_back(p.closure_value);
    row.push_back(p.model_porosity);
    for (std::size_t i = 0; i < r.objective_labels.size(); ++i)
      row.push_back(i < p.objectives.size() ? p.objectives[i] : std::nan(""));
    for (std::size_t i = 0; i < constraint_count; ++i)
      row.push_back(i < p.constraints.size() ? p.constraints[i] : std::nan(""));
    row.push_back(static_cast<std::int64_t>(p.feasible));
    row.push_back(static_cast<std::int64_t>(p.cached));
    row.push_back(p.time_s);
    row.push_back(p.reason);
    csv.add_row(row);
  }
  return csv.str();
}

/// Objective 2 (x) against objective 1 (y): every feasible evaluation, the front(s), the references.
void write_front_plot(const study::Study& study, const study::StudyResult& r, const RunFolder& run) {
  using plot::Series;
  std::vector<Series> series;
  Series all{"evaluations", {}, {}, {180, 180, 180}, true, false};
  for (const auto& p : r.history)
    if (p.feasible) {
      all.x.push_back(p.objectives[1]);
      all.y.push_back(p.objectives[0]);
    }
  series.push_back(all);
  Series search_front{"front (search fidelity)", {}, {}, {31, 119, 180}, true, true};
  for (std::size_t i : r.front) {
    search_front.x.push_back(r.history[i].objectives[1]);
    search_front.y.push_back(r.history[i].objectives[0]);
  }
  series.push_back(search_front);
  if (!r.final_front.empty()) {
    Series final_front{"front (final fidelity)", {}, {}, {255, 127, 14}, true, true};
    for (std::size_t i : r.final_front) {
      final_front.x.push_back(r.final_points[i].objectives[1]);
      final_front.y.push_back(r.final_points[i].objectives[0]);
    }
    series.push_back(final_front);
  }
  const plot::Rgb palette[] = {{214, 39, 40}, {44, 160, 44}, {148, 103, 189},
                               {140, 86, 75}, {227, 119, 194}, {23, 190, 207}};
  for (std::size_t k = 0; k < r.references.size(); ++k) {
    const auto& ref = r.references[k];
    Series s{ref.label, {}, {}, palette[k % 6], true, false};
    if (ref.ok) {  // at the search fidelity ...
      s.x.push_back(ref.objectives[1]);
      s.y.push_back(ref.objectives[0]);
    }
    if (study.final_fidelity && ref.final_ok) {  // ... and at the final one
      s.x.push_back(ref.final_objectives[1]);
      s.y.push_back(ref.final_objectives[0]);
    }
    if (!s.x.empty()) series.push_back(s);
  }
  plot::PlotSpec spec;
  spec.title = study.name + ": " + study.objectives[0] + " against " + study.objectives[1];
  spec.x_label = r.objective_labels[1];
  spec.y_label = r.objective_labels[0];
  for (plot::Format f : {plot::Format::kPng, plot::Format::kSvg, plot::Format::kPdf})
    run.write(std::string("front.") + plot::extension(f), plot::line_plot(series, spec, f));
}

}  // namespace

void write_study_run(const study::Study& study, const study::StudyResult& r,
                     const StudyRunFolder& folder) {
  RunFolder run(folder.out_dir);
  const bool pareto = r.pareto;
  nlohmann::json summary;
  summary["study"] = study.name;
  summary["objectives"] = study.objectives;
  summary["objective_labels"] = r.objective_labels;
  nlohmann::json senses = nlohmann::json::array();
  for (bool m : r.objective_maximised) senses.push_back(m ? "maximise" : "minimise");
  summary["objective_senses"] = senses;
  summary["fidelity"] = fidelity_json(study.fidelity);
  summary["cache"] = folder.cache_path.string();
  summary["model_version"] = study.model_version;
  if (pareto) {
    summary["hypervolume"] = r.hypervolume;
    summary["hypervolume_sweep"] = r.hypervolume_sweep;
    summary["hypervolume_trace"] = r.hypervolume_trace;
    summary["reference_point"] = {r.reference_point[0], r.reference_point[1]};
    nlohmann::json norm = normalisation_json(r.normalisation);
    norm["widened_to_archive"] = r.anchors_widened;
    norm["note"] = "minimised form: maximised objectives are negated";
    summary["normalisation"] = norm;
    if (study.front_method == study::FrontMethod::kBayes) {
      summary["method"] = "bayes";
      summary["bayes"] = {{"acquisition", search::to_string(study.bayes.acquisition)},
                          {"max_evaluations", study.bayes.max_evaluations},
                          {"batch_size", study.bayes.batch_size},
                          {"initial_samples",
                           search::bayes_initial_count(study.bayes, study.variables.size())}};
    } else {
      summary["method"] = search::to_string(study.pareto.method);
      summary["subproblems"] = study.pareto.subproblems;
      summary["chains"] = study.pareto.chains;
    }
  } else {
    summary["algorithm"] = search::to_string(study.search.algorithm);
    summary["returned_point_feasible"] = r.returned_point_feasible;
  }
  if (study.final_fidelity && !r.front.empty()) {
    if (pareto) {
      summary["hypervolume_final"] = r.hypervolume_final;
      nlohmann::json norm = normalisation_json(r.final_normalisation);
      norm["note"] = "extremes of the re-evaluated front (its hypervolume measures spread, not "
                     "distance to the search-fidelity front)";
      summary["normalisation_final"] = norm;
      summary["final_front_size"] = r.final_front.size();
    }
    summary["fidelity_final"] = fidelity_json(*study.final_fidelity);
  }

  run.write("history.csv", history_csv(study, r));

  // The front (or best design): one row and one design file per member.
  std::vector<std::string> header = {"member"};
  for (const auto& v : study.variables) header.push_back(v.key);
  header.push_back("closure_" + r.closure_key);
  for (const auto& label : r.objective_labels) header.push_back(label);
  if (!r.final_points.empty())
    for (const auto& label : r.objective_labels) header.push_back("final_" + label);
  header.push_back("design_file");
  CsvWriter csv(header);
  nlohmann::json members = nlohmann::json::array();
  for (std::size_t k = 0; k < r.front.size(); ++k) {
    const study::Point& p = r.history[r.front[k]];
    char file[64];
    std::snprintf(file, sizeof file, "designs/%s_%02zu.toml", pareto ? "front" : "best", k);
    std::vector<CsvCell> row = {static_cast<std::int64_t>(k)};
    for (double v : p.x) row.push_back(v);
    row.push_back(p.closure_value);
    nlohmann::json m = {{"design_file", file}, {"variables", p.x}};
    for (std::size_t i = 0; i < study.objectives.size(); ++i) {
      row.push_back(p.objectives[i]);
      m[study.objectives[i]] = p.objectives[i];
    }
    if (!r.final_points.empty())
      for (std::size_t i = 0; i < study.objectives.size(); ++i) {
        const study::Point& f = r.final_points[k];
        const double v = f.ok ? f.objectives[i] : std::nan("");
        row.push_back(v);
        m["final_" + study.objectives[i]] = v;
      }
    row.push_back(std::string(file));
    csv.add_row(row);
    members.push_back(m);
    if (p.solved) {
      Design d = p.design;
      d.name = study.name + (pareto ? "_front_" : "_best_") + std::to_string(k);
      d.description = "From study " + study.name + " (" + folder.subcommand + ")";
      run.write(file, design_to_toml(d));
    }
  }
  run.write(pareto ? "pareto.csv" : "best.csv", csv.str());
  summary["front"] = members;

  nlohmann::json refs = nlohmann::json::array();
  for (const auto& ref : r.references) {
    nlohmann::json j = {{"label", ref.label}, {"feasible", ref.ok}};
    if (ref.ok)
      for (std::size_t i = 0; i < ref.objectives.size(); ++i) j[study.objectives[i]] = ref.objectives[i];
    else
      j["reason"] = ref.reason;
    if (study.final_fidelity) {
      j["final_feasible"] = ref.final_ok;
      if (ref.final_ok)
        for (std::size_t i = 0; i < ref.final_objectives.size(); ++i)
          j["final_" + study.objectives[i]] = ref.final_objectives[i];
      else
        j["final_reason"] = ref.final_reason;
    }
    if (ref.placement) {
      j["normalised"] = {ref.normalised[0], ref.normalised[1]};
      j["dominated_by_front"] = ref.placement->dominated;
      j["front_gap_normalised"] = ref.placement->gap;
      j["nearest_member"] = ref.placement->nearest_member;
      j["nearest_distance_normalised"] = ref.placement->nearest;
    }
    refs.push_back(j);
  }
  summary["reference_designs"] = refs;
  summary["reference_placement_note"] =
      "normalised minimised objectives of the search front (ideal 0, nadir 1); gap = min over "
      "members of max_i (member_i - reference_i): negative when the front dominates the reference";

  if (study.objectives.size() == 2) write_front_plot(study, r, run);

  summary["status"] = core::to_string(r.status);
  summary["message"] = r.message;
  summary["evaluations"] = r.evaluations;
  summary["cache_hits"] = r.cache_hits;
  summary["cached_evaluations_total"] = r.cached_total;
  summary["front_size"] = r.front.size();
  summary["wall_time_s"] = r.wall_time_s;
  run.write_json("summary.json", summary);
  nlohmann::json inputs = {{"study", study.file.string()},
                           {"base_design", study.base_path.string()},
                           {"defect", study.defect_path.string()},
                           {"base_design_toml", design_to_toml(study.base)}};
  run.write_manifest(folder.subcommand, inputs,
                     {{"seed", study.fidelity.seeds}, {"threads", folder.threads}});
  if (folder.before_commit) folder.before_commit(run.staging_dir());  // report.html (cmd_search.cpp)
  run.commit();
}

}  // namespace fgs::io
