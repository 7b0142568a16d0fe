#include "io/study_io.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>

#include "core/error.hpp"
#include "evaluate/regeneration.hpp"
#include "evaluate/scaffold_case.hpp"
#include "io/csv.hpp"
#include "io/design_io.hpp"
#include "io/plot.hpp"
#include "io/run_folder.hpp"
#include "io/strict_toml.hpp"
#include "objectives/objective.hpp"
#include "porosity/closure.hpp"
#include "search/cache.hpp"

namespace fgs::io {

namespace fs = std::filesystem;
using geometry::ClosureVariable;
using geometry::Design;
using geometry::ProfileFamily;

// ---------------------------------------------------------------------------------------------
// Design keys
namespace {

const std::vector<std::string> kScalarKeys = {
    "profile.pore_mm",           "profile.scale",
    "profile.axial.pore_start_mm", "profile.axial.pore_end_mm", "profile.axial.exponent",
    "profile.radial.pore_start_mm", "profile.radial.pore_end_mm", "profile.radial.factor_start",
    "profile.radial.factor_end",  "profile.radial.exponent",
    "lattice.cell_mm",            "lattice.strut_ratio",        "lattice.level",
};
const std::vector<std::string> kArrayKeys = {"profile.axial.pore_mm", "profile.radial.pore_mm",
                                             "profile.radial.factor"};

/// Pointer to the design value named by `key` (null if the key is unknown or out of range).
double* field(Design& d, const std::string& key) {
  if (key == "profile.pore_mm") return &d.profile.pore_mm;
  if (key == "profile.scale") return &d.profile.scale;
  if (key == "profile.axial.pore_start_mm") return &d.profile.axial.start;
  if (key == "profile.axial.pore_end_mm") return &d.profile.axial.end;
  if (key == "profile.axial.exponent") return &d.profile.axial.exponent;
  if (key == "profile.radial.pore_start_mm" || key == "profile.radial.factor_start")
    return &d.profile.radial.start;
  if (key == "profile.radial.pore_end_mm" || key == "profile.radial.factor_end")
    return &d.profile.radial.end;
  if (key == "profile.radial.exponent") return &d.profile.radial.exponent;
  if (key == "lattice.cell_mm") return &d.lattice.cell_mm;
  if (key == "lattice.strut_ratio") return &d.lattice.strut_ratio;
  if (key == "lattice.level") return &d.lattice.level;
  const auto open = key.find('[');
  if (open == std::string::npos || key.back() != ']') return nullptr;
  const std::string base = key.substr(0, open);
  const std::string index_text = key.substr(open + 1, key.size() - open - 2);
  if (index_text.empty() || index_text.size() > 3 ||
      !std::all_of(index_text.begin(), index_text.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return nullptr;
  const std::size_t index = std::stoul(index_text);
  std::vector<double>* values = nullptr;
  if (base == "profile.axial.pore_mm") values = &d.profile.axial.values;
  if (base == "profile.radial.pore_mm" || base == "profile.radial.factor")
    values = &d.profile.radial.values;
  if (!values || index >= values->size()) return nullptr;
  return &(*values)[index];
}

/// True if `key` means something for the design's profile family and shapes.
bool relevant(const Design& d, const std::string& key) {
  const auto fam = d.profile.family;
  const bool axial = fam == ProfileFamily::kAxial || fam == ProfileFamily::kAxialRadial;
  const bool radial = fam == ProfileFamily::kRadial || fam == ProfileFamily::kAxialRadial;
  const bool radial_pores = fam == ProfileFamily::kRadial;
  auto starts = [&](const char* prefix) { return key.rfind(prefix, 0) == 0; };
  if (key == "profile.pore_mm") return fam == ProfileFamily::kUniform;
  if (starts("profile.axial.")) {
    if (!axial) return false;
    if (key == "profile.axial.exponent") return d.profile.axial.shape == geometry::Shape::kPower;
    const bool piecewise = d.profile.axial.shape == geometry::Shape::kPiecewise;
    return starts("profile.axial.pore_mm[") ? piecewise : !piecewise;
  }
  if (starts("profile.radial.")) {
    if (!radial) return false;
    if (key == "profile.radial.exponent") return d.profile.radial.shape == geometry::Shape::kPower;
    const bool piecewise = d.profile.radial.shape == geometry::Shape::kPiecewise;
    if (starts("profile.radial.pore_mm[")) return piecewise && radial_pores;
    if (starts("profile.radial.factor[")) return piecewise && !radial_pores;
    if (piecewise) return false;
    return key.find(radial_pores ? "pore_" : "factor_") != std::string::npos;
  }
  return true;
}

/// The design key the closure variable solves (so a study cannot also search it).
std::string closure_key(const Design& d) {
  const bool radial = d.profile.family == ProfileFamily::kRadial;
  switch (d.closure.variable) {
    case ClosureVariable::kCellSize: return "lattice.cell_mm";
    case ClosureVariable::kStrutRatio: return "lattice.strut_ratio";
    case ClosureVariable::kLevel: return "lattice.level";
    case ClosureVariable::kPoreScale: return "profile.scale";
    case ClosureVariable::kPoreStart:
      return radial ? "profile.radial.pore_start_mm" : "profile.axial.pore_start_mm";
    case ClosureVariable::kPoreEnd:
      return radial ? "profile.radial.pore_end_mm" : "profile.axial.pore_end_mm";
  }
  return "";
}

double closure_value(const Design& d) {
  Design copy = d;
  double* v = field(copy, closure_key(d));
  return v ? *v : std::nan("");
}

template <typename Enum>
Enum enum_from(const StrictTable& t, const std::string& key, const std::vector<std::string>& names) {
  const std::string value = t.string(key, names);
  return static_cast<Enum>(std::find(names.begin(), names.end(), value) - names.begin());
}

StudyFidelity read_fidelity(const StrictTable& t) {
  StudyFidelity f;
  auto& fd = f.fidelity;
  fd.horizon_days = static_cast<int>(t.integer("horizon_days", {0, 1000}));
  fd.fe_element_mm = t.number_or("fe_element_mm", fd.fe_element_mm, {0.0, 10.0, true});
  fd.lattice_mm = t.number_or("lattice_mm", fd.lattice_mm, {0.0, 10.0, true});
  fd.fe_update_every_days =
      static_cast<int>(t.integer_or("fe_update_every_days", fd.fe_update_every_days, {1, 1000}));
  fd.first_fe_update_day =
      static_cast<int>(t.integer_or("first_fe_update_day", fd.first_fe_update_day, {0, 1000}));
  if (t.has("stimulus"))
    fd.stimulus = enum_from<evaluate::StimulusModel>(t, "stimulus", {"poroelastic", "elastic"});
  const double ratio = fd.fe_element_mm / fd.lattice_mm;
  if (std::abs(ratio - std::round(ratio)) > 1e-9 * ratio)
    t.fail("fe_element_mm", format_number(fd.fe_element_mm), "must be an integer multiple of lattice_mm");
  if (t.has("seeds")) {
    f.seeds.clear();
    for (double s : t.numbers("seeds", 1, 64, {0, 9.0e15})) {
      if (s != std::floor(s)) t.fail("seeds", format_number(s), "must be whole numbers");
      f.seeds.push_back(static_cast<std::uint64_t>(s));
    }
  }
  return f;
}

search::Algorithm read_algorithm(const StrictTable& t, const std::string& key,
                                 search::Algorithm fallback) {
  if (!t.has(key)) return fallback;
  return *search::algorithm_from_name(t.string(key, search::algorithm_names()));
}

}  // namespace

std::vector<std::string> design_keys() {
  std::vector<std::string> keys = kScalarKeys;
  for (const auto& k : kArrayKeys) keys.push_back(k + "[i]");
  return keys;
}

Design apply_variables(const Study& study, std::span<const double> x) {
  Design d = study.base;
  for (std::size_t i = 0; i < study.variables.size() && i < x.size(); ++i)
    if (double* v = field(d, study.variables[i].key)) *v = x[i];
  return d;
}

std::vector<double> variable_values(const Study& study, const Design& design) {
  Design d = design;
  std::vector<double> x;
  for (const auto& v : study.variables) {
    const double* p = field(d, v.key);
    x.push_back(p ? *p : 0.5 * (v.lower + v.upper));
  }
  return x;
}

// ---------------------------------------------------------------------------------------------
// Reading
Study parse_study(const std::string& text, const std::string& name, const fs::path& base_dir) {
  const StrictDocument doc = StrictDocument::from_string(text, name);
  doc.require_schema(1);
  const StrictTable root = doc.root();
  Study s;
  s.file = name;
  s.name = root.string("name");
  s.description = root.string_or("description", "");
  s.defect_path = base_dir / root.string("defect");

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
  s.base.closure.target_porosity =
      design.number_or("target_porosity", s.base.closure.target_porosity, {0.0, 1.0, true});
  s.closure_panels = static_cast<int>(design.integer_or("closure_panels", 64, {8, 4096}));
  if (auto v = geometry::validate(s.base); !v.ok())
    design.fail("base", s.base_path.string(),
                "the design with the study's overrides is valid (" + v.key + ": " + v.value + ": " +
                    v.rule + ")");

  const std::string solved_key = closure_key(s.base);
  for (const StrictTable& t : root.tables("variables")) {
    StudyVariable v;
    v.key = t.string("key");
    Design probe = s.base;
    if (!field(probe, v.key) || !relevant(s.base, v.key))
      t.fail("key", v.key, "a design key of the base design (one of: " + [] {
        std::string all;
        for (const auto& k : design_keys()) all += (all.empty() ? "" : ", ") + k;
        return all;
      }() + ")");
    if (v.key == solved_key)
      t.fail("key", v.key, "not the closure variable, which the porosity closure solves");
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
    if (!objectives::find_objective(value)) {
      std::string all;
      for (const auto& n : objectives::objective_names()) all += (all.empty() ? "" : ", ") + n;
      t.fail(key, value, "a registered objective (" + all + ")");
    }
    return value;
  };
  for (const StrictTable& t : root.tables("objectives")) s.objectives.push_back(check_objective(t, "name"));
  if (s.objectives.empty()) root.fail("objectives", "[]", "at least one [[objectives]] table");
  if (s.objectives.size() > 2) root.fail("objectives", std::to_string(s.objectives.size()), "one or two");
  if (s.objectives.size() == 2 && s.objectives[0] == s.objectives[1])
    root.fail("objectives", s.objectives[1], "two different objectives");
  for (const StrictTable& t : root.tables("constraints")) {
    StudyConstraint c;
    c.name = check_objective(t, "name");
    if (t.has("max")) c.max = t.number("max");
    if (t.has("min")) c.min = t.number("min");
    if (!c.max && !c.min) t.fail("max", "", "a max and/or a min");
    if (c.max && c.min && !(*c.min < *c.max)) t.fail("min", format_number(*c.min), "min < max");
    s.constraints.push_back(c);
  }

  const StrictTable fid = root.table("fidelity");
  s.fidelity = read_fidelity(fid);
  if (auto final_table = fid.table_opt("final")) s.final_fidelity = read_fidelity(*final_table);

  if (auto t = root.table_opt("search")) {
    auto& o = s.search;
    o.algorithm = read_algorithm(*t, "algorithm", o.algorithm);
    o.local = read_algorithm(*t, "local", o.local);
    o.max_evaluations = static_cast<int>(t->integer_or("max_evaluations", 60, {1, 1000000}));
    o.xtol_rel = t->number_or("xtol_rel", 1e-3, {0.0, 1.0});
    o.initial_step = t->number_or("initial_step", 0.2, {0.0, 1.0, true});
    o.restarts = static_cast<int>(t->integer_or("restarts", o.restarts, {0, 100}));
    o.seed = static_cast<std::uint64_t>(t->integer_or("seed", 1, {0, 9.0e15}));
    if (auto rule = o.validate(); !rule.empty()) t->fail("local", to_string(o.local), rule);
  } else {
    s.search.max_evaluations = 60;
    s.search.xtol_rel = 1e-3;
    s.search.initial_step = 0.2;
  }
  if (auto t = root.table_opt("pareto")) {
    auto& p = s.pareto;
    if (t->has("method"))
      p.method = *search::scalarisation_from_name(
          t->string("method", {"epsilon", "tchebycheff", "weighted_sum"}));
    p.subproblems = static_cast<int>(t->integer_or("subproblems", 6, {1, 1000}));
    p.chains = static_cast<int>(t->integer_or("chains", 2, {1, 1000}));
    p.augmentation = t->number_or("augmentation", 1e-3, {0.0, 0.5});
    p.anchor_search = s.search;
    p.sweep_search = s.search;
    p.anchor_search.max_evaluations =
        static_cast<int>(t->integer_or("anchor_evaluations", 20, {1, 1000000}));
    p.sweep_search.max_evaluations =
        static_cast<int>(t->integer_or("subproblem_evaluations", 10, {1, 1000000}));
    const auto algorithm = read_algorithm(*t, "algorithm", s.search.algorithm);
    p.anchor_search.algorithm = p.sweep_search.algorithm = algorithm;
    p.anchor_tolerance = t->number_or("anchor_tolerance", 1e-3, {0.0, 1.0});
    // -1 (absent): 2 * variables + 1; 0: no initial design.
    p.initial_samples = static_cast<int>(t->integer_or(
        "initial_samples", 2 * static_cast<std::int64_t>(s.variables.size()) + 1, {0, 10000}));
    if (t->has("reference")) {
      const auto r = t->numbers("reference", 2, 2, {1.0, 100.0, true});
      p.reference = {r[0], r[1]};
    }
  } else {
    s.pareto.initial_samples = 2 * static_cast<int>(s.variables.size()) + 1;
    s.pareto.subproblems = 6;
    s.pareto.chains = 2;
    s.pareto.anchor_search = s.pareto.sweep_search = s.search;
    s.pareto.anchor_search.max_evaluations = 20;
    s.pareto.sweep_search.max_evaluations = 10;
  }

  s.pareto.seed = s.search.seed;  // the initial design is seeded from the study seed
  for (const StrictTable& t : root.tables("reference")) {
    StudyReference r;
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

Study load_study(const std::string& path) {
  const std::string text = read_file(path);
  Study s = parse_study(text, path, fs::path(path).parent_path());
  s.file = path;
  return s;
}

// ---------------------------------------------------------------------------------------------
// Running
namespace {

struct Candidate {
  bool ok = false;
  std::string reason;
  Design solved;
  double model_porosity = 0;
};

Candidate solve_candidate(const Design& design, int panels) {
  Candidate c;
  if (auto v = geometry::validate(design); !v.ok()) {
    c.reason = v.key + ": " + v.value + ": " + v.rule;
    return c;
  }
  porosity::ClosureOptions closure;
  closure.panels = panels;
  const porosity::ClosureResult r = porosity::close(design, closure);
  if (r.status != core::SolveStatus::kConverged) {
    c.reason = "porosity closure " + std::string(core::to_string(r.status)) +
               (r.infeasible_key.empty() ? "" : ": " + r.infeasible_key + ": " + r.infeasible_rule);
    return c;
  }
  c.ok = true;
  c.solved = r.design;
  c.model_porosity = r.model_porosity;
  return c;
}

/// Closures of the run's candidates, keyed by the exact variable values (a closure can take a second
/// on a two-dimensional profile, and each candidate is needed for its key, its evaluation and output).
class CandidateMemo {
 public:
  explicit CandidateMemo(const Study& study) : study_(study) {}
  Candidate get(std::span<const double> x) {
    const std::string key = search::default_key(x);
    {
      std::lock_guard lock(mutex_);
      if (auto it = map_.find(key); it != map_.end()) return it->second;
    }
    Candidate c = solve_candidate(apply_variables(study_, x), study_.closure_panels);
    std::lock_guard lock(mutex_);
    map_.emplace(key, c);
    return c;
  }

 private:
  const Study& study_;
  std::mutex mutex_;
  std::map<std::string, Candidate> map_;
};

std::string hash_hex(const std::string& text) {
  std::uint64_t a = 1469598103934665603ull, b = 0x9e3779b97f4a7c15ull;
  for (unsigned char ch : text) {
    a = (a ^ ch) * 1099511628211ull;
    b = (b ^ ch) * 0x100000001b3ull + 0x7f4a7c15;
  }
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%016llx%016llx", static_cast<unsigned long long>(a),
                static_cast<unsigned long long>(b));
  return buffer;
}

std::string fidelity_text(const StudyFidelity& f) {
  const auto& d = f.fidelity;
  std::string t = "horizon_days=" + std::to_string(d.horizon_days) +
                  " fe_element_mm=" + format_number(d.fe_element_mm) +
                  " lattice_mm=" + format_number(d.lattice_mm) +
                  " fe_update_every_days=" + std::to_string(d.fe_update_every_days) +
                  " first_fe_update_day=" + std::to_string(d.first_fe_update_day) +
                  " stimulus=" + evaluate::to_string(d.stimulus) + " seeds=";
  for (auto s : f.seeds) t += std::to_string(s) + ",";
  return t;
}

/// Cache key: the solved design, the fidelity and the seeds (hashed).
std::string candidate_key(const Candidate& c, const StudyFidelity& f, std::span<const double> x) {
  if (!c.ok) return "unsolved:" + search::default_key(x);
  return "design:" + hash_hex(design_to_toml(c.solved) + "\n" + fidelity_text(f));
}

/// Objectives (minimised form, study order) and scaled constraints of a solved design.
search::Outcome evaluate_candidate(const Study& study, const Candidate& c, const StudyFidelity& f,
                                   const DesignEvaluator& evaluator) {
  search::Outcome out;
  if (!c.ok) {
    out.ok = false;
    out.reason = c.reason;
    return out;
  }
  std::map<std::string, double> sums;
  for (auto seed : f.seeds) {
    evaluate::Fidelity fd = f.fidelity;
    fd.seed = seed;
    const evaluate::Evaluation e = evaluator(c.solved, fd);
    if (!e.feasible) {
      out.ok = false;
      out.reason = e.infeasible_reason.empty() ? "evaluation infeasible" : e.infeasible_reason;
      return out;
    }
    auto add = [&](const std::string& name) {
      sums[name] += objectives::find_objective(name)->compute(e) / f.seeds.size();
    };
    for (const auto& n : study.objectives) add(n);
    for (const auto& con : study.constraints)
      if (!std::count(study.objectives.begin(), study.objectives.end(), con.name)) add(con.name);
  }
  for (const auto& [name, value] : sums)
    if (!std::isfinite(value)) {
      out.ok = false;
      out.reason = "objective " + name + " is not computable from the evaluation";
      return out;
    }
  for (const auto& n : study.objectives)
    out.objectives.push_back(objectives::as_minimised(*objectives::find_objective(n), sums[n]));
  for (const auto& con : study.constraints) {
    const double v = sums[con.name];
    // Scaled by the bound so COBYLA sees constraints of order one.
    if (con.max) out.constraints.push_back((v - *con.max) / std::max(1.0, std::abs(*con.max)));
    if (con.min) out.constraints.push_back((*con.min - v) / std::max(1.0, std::abs(*con.min)));
  }
  return out;
}

std::size_t constraint_count(const Study& s) {
  std::size_t n = 0;
  for (const auto& c : s.constraints) n += (c.max ? 1 : 0) + (c.min ? 1 : 0);
  return n;
}

search::Problem make_problem(const Study& study, const StudyFidelity& f,
                             const DesignEvaluator& evaluator, CandidateMemo& memo) {
  search::Problem p;
  for (const auto& v : study.variables) p.variables.push_back({v.key, v.lower, v.upper});
  p.objective_count = study.objectives.size();
  p.constraint_count = constraint_count(study);
  p.key = [&f, &memo](std::span<const double> x) { return candidate_key(memo.get(x), f, x); };
  p.evaluate = [&study, &f, &evaluator, &memo](std::span<const double> x) {
    return evaluate_candidate(study, memo.get(x), f, evaluator);
  };
  return p;
}

}  // namespace

DesignEvaluator coupled_evaluator(const defect::DefectSpec& spec) {
  return [&spec](const geometry::Design& design, const evaluate::Fidelity& fidelity) {
    evaluate::Evaluation e;
    evaluate::ScaffoldCase c;
    try {
      c = evaluate::build_case(design, spec);
    } catch (const core::InputError& error) {
      e.feasible = false;
      e.infeasible_reason = error.what();
      return e;
    }
    if (!c.feasible) {
      e.feasible = false;
      e.infeasible_reason = c.infeasible_reason;
      return e;
    }
    evaluate::RegenerationOptions ro;
    ro.fidelity = fidelity;
    ro.elastic.threads = 1;  // candidates run concurrently; each solve on one thread
    try {
      return evaluate::run_regeneration(c, ro).evaluation;
    } catch (const std::exception& error) {
      // A solver that fails on one candidate makes that candidate infeasible (recorded with the
      // reason, and cached like any other outcome); the search goes on.
      e.feasible = false;
      e.infeasible_reason = std::string("evaluation failed: ") + error.what();
      return e;
    }
  };
}

search::Problem study_problem(const Study& study, const StudyFidelity& f,
                              const DesignEvaluator& evaluator) {
  auto memo = std::make_shared<CandidateMemo>(study);
  search::Problem p;
  for (const auto& v : study.variables) p.variables.push_back({v.key, v.lower, v.upper});
  p.objective_count = study.objectives.size();
  p.constraint_count = constraint_count(study);
  p.key = [&f, memo](std::span<const double> x) { return candidate_key(memo->get(x), f, x); };
  p.evaluate = [&study, &f, &evaluator, memo](std::span<const double> x) {
    return evaluate_candidate(study, memo->get(x), f, evaluator);
  };
  return p;
}

FrontPlacement place_against_front(const std::vector<search::Point2>& front, search::Point2 r) {
  FrontPlacement out;
  out.gap = std::numeric_limits<double>::infinity();
  out.nearest = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < front.size(); ++k) {
    const auto& p = front[k];
    if (p[0] <= r[0] && p[1] <= r[1] && (p[0] < r[0] || p[1] < r[1])) out.dominated = true;
    out.gap = std::min(out.gap, std::max(p[0] - r[0], p[1] - r[1]));
    const double d = std::hypot(p[0] - r[0], p[1] - r[1]);
    if (d < out.nearest) {
      out.nearest = d;
      out.nearest_member = k;
    }
  }
  return out;
}

namespace {

/// Raw (study-unit) value of objective i from a minimised outcome value.
double raw_value(const Study& s, std::size_t i, double minimised) {
  return objectives::as_minimised(*objectives::find_objective(s.objectives[i]), minimised);
}

std::string objective_label(const Study& s, std::size_t i) {
  const auto* o = objectives::find_objective(s.objectives[i]);
  return o->name + " [" + o->unit + "]";
}

nlohmann::json fidelity_json(const StudyFidelity& f) {
  const auto& d = f.fidelity;
  return {{"horizon_days", d.horizon_days},           {"fe_element_mm", d.fe_element_mm},
          {"lattice_mm", d.lattice_mm},               {"fe_update_every_days", d.fe_update_every_days},
          {"first_fe_update_day", d.first_fe_update_day}, {"stimulus", evaluate::to_string(d.stimulus)},
          {"seeds", f.seeds}};
}

std::string history_csv(const Study& s, const search::Problem& p,
                        const std::vector<search::Record>& history, double tol, CandidateMemo& memo) {
  std::vector<std::string> header = {"evaluation", "task"};
  for (const auto& v : s.variables) header.push_back(v.key);
  header.push_back("closure_" + closure_key(s.base));
  header.push_back("model_porosity");
  for (std::size_t i = 0; i < s.objectives.size(); ++i) header.push_back(objective_label(s, i));
  for (std::size_t i = 0; i < p.constraint_count; ++i) header.push_back("g" + std::to_string(i));
  for (const char* h : {"feasible", "cached", "time_s", "reason"}) header.push_back(h);
  CsvWriter csv(header);
  std::int64_t index = 0;
  for (const auto& r : history) {
    std::vector<CsvCell> row = {index++, static_cast<std::int64_t>(r.task)};
    for (double v : r.x) row.push_back(v);
    const Candidate c = memo.get(r.x);
    row.push_back(c.ok ? closure_value(c.solved) : std::nan(""));
    row.push_back(c.ok ? c.model_porosity : std::nan(""));
    for (std::size_t i = 0; i < s.objectives.size(); ++i)
      row.push_back(r.outcome.ok && i < r.outcome.objectives.size()
                        ? raw_value(s, i, r.outcome.objectives[i])
                        : std::nan(""));
    for (std::size_t i = 0; i < p.constraint_count; ++i)
      row.push_back(r.outcome.ok && i < r.outcome.constraints.size() ? r.outcome.constraints[i]
                                                                     : std::nan(""));
    row.push_back(static_cast<std::int64_t>(r.feasible(p, tol)));
    row.push_back(static_cast<std::int64_t>(r.cached));
    row.push_back(r.outcome.time_s);
    row.push_back(r.outcome.reason);
    csv.add_row(row);
  }
  return csv.str();
}

}  // namespace

StudyRunResult run_study(const Study& study, const DesignEvaluator& evaluator,
                         const StudyRunOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  StudyRunResult result;
  if (options.pareto && study.objectives.size() != 2)
    throw core::InputError(study.file.string(), "objectives", std::to_string(study.objectives.size()),
                           "exactly two [[objectives]] for a Pareto study");
  RunFolder run(options.out_dir);
  const fs::path cache_path =
      options.cache_path.empty() ? fs::path(options.out_dir.string() + ".cache") : options.cache_path;
  search::FileCache cache(cache_path);
  auto say = [&](const std::string& line, bool final) {
    if (options.progress) options.progress(line, final);
  };
  if (cache.loaded() > 0)
    say("resuming: " + std::to_string(cache.loaded()) + " cached evaluations in " +
            cache_path.string(), true);

  CandidateMemo memo(study);
  const search::Problem problem = make_problem(study, study.fidelity, evaluator, memo);
  const double tol = study.search.constraint_tol;
  std::vector<search::Record> history;
  std::vector<std::size_t> front;  // indices into history
  nlohmann::json summary;
  summary["study"] = study.name;
  summary["objectives"] = study.objectives;
  summary["fidelity"] = fidelity_json(study.fidelity);
  summary["cache"] = cache_path.string();
  auto format_value = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.4g", v);
    return std::string(b);
  };

  search::Normalisation norm;
  if (options.pareto) {
    search::ParetoOptions po = study.pareto;
    po.threads = options.threads;
    const int total = po.subproblems;
    const search::ParetoResult r = search::pareto_front(
        problem, {0, 1}, po, &cache, [&](const search::ParetoProgress& s) {
          std::string line = "evaluations " + std::to_string(s.evaluations) + " (" +
                             std::to_string(s.cache_hits) + " cached), sub-problems " +
                             std::to_string(s.subproblems_done) + "/" + std::to_string(total);
          if (std::isfinite(s.best_f[0]))
            line += ", best " + study.objectives[0] + " " + format_value(raw_value(study, 0, s.best_f[0])) +
                    ", best " + study.objectives[1] + " " + format_value(raw_value(study, 1, s.best_f[1]));
          if (s.normalised) line += ", hypervolume " + format_value(s.hypervolume);
          say(line, false);
        });
    history = r.history;
    front = r.archive;
    norm = r.normalisation;
    result.status = r.status;
    result.message = r.message;
    result.evaluations = r.evaluations;
    result.cache_hits = r.cache_hits;
    result.hypervolume = r.hypervolume;
    summary["hypervolume"] = r.hypervolume;
    summary["hypervolume_sweep"] = r.hypervolume_sweep;
    summary["reference_point"] = {r.reference[0], r.reference[1]};
    summary["normalisation"] = {{"ideal", {r.normalisation.ideal[0], r.normalisation.ideal[1]}},
                                {"nadir", {r.normalisation.nadir[0], r.normalisation.nadir[1]}},
                                {"widened_to_archive", r.anchors_widened},
                                {"note", "minimised form: maximised objectives are negated"}};
    summary["method"] = search::to_string(po.method);
    summary["subproblems"] = po.subproblems;
    summary["chains"] = po.chains;
  } else {
    const auto x0 = variable_values(study, study.base);
    const search::SearchResult r = search::minimise(problem, 0, study.search, &cache, x0);
    history = r.history;
    result.status = r.status;
    result.message = r.message;
    result.evaluations = static_cast<long>(cache.size());
    for (std::size_t i = 0; i < history.size(); ++i)
      if (history[i].x == r.best.x && r.status != core::SolveStatus::kInfeasible) {
        front = {i};
        break;
      }
    long fresh = 0, hits = 0;
    for (const auto& h : history) (h.cached ? hits : fresh) += 1;
    result.evaluations = fresh;
    result.cache_hits = hits;
    summary["algorithm"] = search::to_string(study.search.algorithm);
    summary["returned_point_feasible"] = r.returned_point_feasible;
  }
  result.front_size = front.size();
  say("evaluations " + std::to_string(result.evaluations) + " (" + std::to_string(result.cache_hits) +
          " cached), front " + std::to_string(front.size()) + " designs" +
          (options.pareto ? ", hypervolume " + format_value(result.hypervolume) : ""),
      true);

  // Reference designs at the search fidelity and, with a final fidelity, there too (cached like
  // candidates; evaluated concurrently).
  struct RefPoint {
    std::string label;
    bool ok = false;
    std::vector<double> raw;
    std::string reason;
  };
  auto reference_point = [&](const StudyReference& ref, const StudyFidelity& f) {
    const Candidate c = solve_candidate(ref.design, study.closure_panels);
    const std::string key = candidate_key(c, f, {});
    search::Outcome out;
    if (auto hit = cache.find(key)) {
      out = *hit;
    } else {
      out = evaluate_candidate(study, c, f, evaluator);
      cache.store(key, out);
    }
    RefPoint p{ref.label, out.ok, {}, out.reason};
    for (std::size_t i = 0; out.ok && i < out.objectives.size(); ++i)
      p.raw.push_back(raw_value(study, i, out.objectives[i]));
    return p;
  };
  const std::size_t nref = study.references.size();
  const bool refs_final = study.final_fidelity.has_value();
  std::vector<RefPoint> refs(nref), refs_at_final(refs_final ? nref : 0);
  {
    const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
    const int jobs = static_cast<int>(nref * (refs_final ? 2 : 1));
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int j = 0; j < jobs; ++j) {
      const std::size_t k = static_cast<std::size_t>(j) % nref;
      if (static_cast<std::size_t>(j) < nref) refs[k] = reference_point(study.references[k], study.fidelity);
      else refs_at_final[k] = reference_point(study.references[k], *study.final_fidelity);
    }
  }

  // Multi-fidelity: the front again at the final fidelity.
  std::vector<search::Record> final_records;
  std::vector<std::size_t> final_front;
  if (study.final_fidelity && !front.empty()) {
    const search::Problem final_problem =
        make_problem(study, *study.final_fidelity, evaluator, memo);
    search::Evaluator final_eval(final_problem, &cache);
    final_records.resize(front.size());
    const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (std::size_t k = 0; k < front.size(); ++k)
      final_records[k] = final_eval.evaluate(history[front[k]].x, static_cast<int>(k));
    if (options.pareto) {
      final_front = search::archive_of(final_problem, final_records, {0, 1}, tol);
      // The horizons differ, so the final front is normalised by its own extremes.
      search::Normalisation final_norm;
      if (!final_front.empty()) {
        const auto& lo = final_records[final_front.front()].outcome.objectives;
        const auto& hi = final_records[final_front.back()].outcome.objectives;
        final_norm.ideal = {lo[0], hi[1]};
        final_norm.nadir = {hi[0], lo[1]};
        for (int i = 0; i < 2; ++i)
          if (!(final_norm.nadir[i] > final_norm.ideal[i])) final_norm.nadir[i] = final_norm.ideal[i] + 1;
      }
      result.hypervolume_final = search::normalised_hypervolume(
          final_records, final_front, {0, 1}, final_norm, study.pareto.reference);
      summary["hypervolume_final"] = result.hypervolume_final;
      summary["normalisation_final"] = {
          {"ideal", {final_norm.ideal[0], final_norm.ideal[1]}},
          {"nadir", {final_norm.nadir[0], final_norm.nadir[1]}},
          {"note", "extremes of the re-evaluated front (its hypervolume measures spread, not "
                   "distance to the search-fidelity front)"}};
      summary["final_front_size"] = final_front.size();
    }
    summary["fidelity_final"] = fidelity_json(*study.final_fidelity);
    say("final fidelity: " + std::to_string(final_eval.evaluations()) + " evaluations" +
            (options.pareto ? ", hypervolume " + format_value(result.hypervolume_final) : ""),
        true);
  }

  // Files.
  run.write("history.csv", history_csv(study, problem, history, tol, memo));
  {
    std::vector<std::string> header = {"member"};
    for (const auto& v : study.variables) header.push_back(v.key);
    header.push_back("closure_" + closure_key(study.base));
    for (std::size_t i = 0; i < study.objectives.size(); ++i) header.push_back(objective_label(study, i));
    if (!final_records.empty())
      for (std::size_t i = 0; i < study.objectives.size(); ++i)
        header.push_back("final_" + objective_label(study, i));
    header.push_back("design_file");
    CsvWriter csv(header);
    nlohmann::json members = nlohmann::json::array();
    for (std::size_t k = 0; k < front.size(); ++k) {
      const auto& r = history[front[k]];
      const Candidate c = memo.get(r.x);
      char file[64];
      std::snprintf(file, sizeof file, "designs/%s_%02zu.toml", options.pareto ? "front" : "best", k);
      std::vector<CsvCell> row = {static_cast<std::int64_t>(k)};
      for (double v : r.x) row.push_back(v);
      row.push_back(c.ok ? closure_value(c.solved) : std::nan(""));
      nlohmann::json m = {{"design_file", file}, {"variables", r.x}};
      for (std::size_t i = 0; i < study.objectives.size(); ++i) {
        const double v = raw_value(study, i, r.outcome.objectives[i]);
        row.push_back(v);
        m[study.objectives[i]] = v;
      }
      if (!final_records.empty())
        for (std::size_t i = 0; i < study.objectives.size(); ++i) {
          const auto& f = final_records[k];
          const double v = f.outcome.ok ? raw_value(study, i, f.outcome.objectives[i]) : std::nan("");
          row.push_back(v);
          m["final_" + study.objectives[i]] = v;
        }
      row.push_back(std::string(file));
      csv.add_row(row);
      members.push_back(m);
      if (c.ok) {
        Design d = c.solved;
        d.name = study.name + (options.pareto ? "_front_" : "_best_") + std::to_string(k);
        d.description = "From study " + study.name + " (" + options.subcommand + ")";
        run.write(file, design_to_toml(d));
      }
    }
    if (options.pareto) run.write("pareto.csv", csv.str());
    else run.write("best.csv", csv.str());
    summary["front"] = members;
  }
  nlohmann::json ref_json = nlohmann::json::array();
  for (std::size_t k = 0; k < refs.size(); ++k) {
    const auto& r = refs[k];
    nlohmann::json j = {{"label", r.label}, {"feasible", r.ok}};
    if (r.ok)
      for (std::size_t i = 0; i < r.raw.size(); ++i) j[study.objectives[i]] = r.raw[i];
    else
      j["reason"] = r.reason;
    if (refs_final) {
      const auto& f = refs_at_final[k];
      j["final_feasible"] = f.ok;
      if (f.ok)
        for (std::size_t i = 0; i < f.raw.size(); ++i) j["final_" + study.objectives[i]] = f.raw[i];
      else
        j["final_reason"] = f.reason;
    }
    if (r.ok && options.pareto && !front.empty() && r.raw.size() == 2) {
      // Placement against the search-fidelity front, in the front's normalised minimised objectives.
      std::vector<search::Point2> members;
      for (std::size_t i : front)
        members.push_back(norm.normalise(
            search::Point2{history[i].outcome.objectives[0], history[i].outcome.objectives[1]}));
      const search::Point2 u = norm.normalise(search::Point2{
          objectives::as_minimised(*objectives::find_objective(study.objectives[0]), r.raw[0]),
          objectives::as_minimised(*objectives::find_objective(study.objectives[1]), r.raw[1])});
      const FrontPlacement pl = place_against_front(members, u);
      j["normalised"] = {u[0], u[1]};
      j["dominated_by_front"] = pl.dominated;
      j["front_gap_normalised"] = pl.gap;
      j["nearest_member"] = pl.nearest_member;
      j["nearest_distance_normalised"] = pl.nearest;
      char line[256];
      std::snprintf(line, sizeof line, "reference %s: %s by the front (gap %+.3f, nearest member %zu at %.3f, normalised)",
                    r.label.c_str(), pl.dominated ? "dominated" : "not dominated", pl.gap,
                    pl.nearest_member, pl.nearest);
      say(line, true);
    }
    ref_json.push_back(j);
  }
  summary["reference_designs"] = ref_json;
  summary["reference_placement_note"] =
      "normalised minimised objectives of the search front (ideal 0, nadir 1); gap = min over "
      "members of max_i (member_i - reference_i): negative when the front dominates the reference";

  // Front plot: objective 2 (x) against objective 1 (y), every evaluation, front(s), references.
  if (study.objectives.size() == 2) {
    std::vector<Series> series;
    Series all{"evaluations", {}, {}, {180, 180, 180}, true, false};
    for (const auto& r : history)
      if (r.feasible(problem, tol)) {
        all.x.push_back(raw_value(study, 1, r.outcome.objectives[1]));
        all.y.push_back(raw_value(study, 0, r.outcome.objectives[0]));
      }
    series.push_back(all);
    Series fs_series{"front (search fidelity)", {}, {}, {31, 119, 180}, true, true};
    for (std::size_t i : front) {
      fs_series.x.push_back(raw_value(study, 1, history[i].outcome.objectives[1]));
      fs_series.y.push_back(raw_value(study, 0, history[i].outcome.objectives[0]));
    }
    series.push_back(fs_series);
    if (!final_front.empty()) {
      Series ff{"front (final fidelity)", {}, {}, {255, 127, 14}, true, true};
      for (std::size_t i : final_front) {
        ff.x.push_back(raw_value(study, 1, final_records[i].outcome.objectives[1]));
        ff.y.push_back(raw_value(study, 0, final_records[i].outcome.objectives[0]));
      }
      series.push_back(ff);
    }
    const Rgb palette[] = {{214, 39, 40}, {44, 160, 44}, {148, 103, 189},
                           {140, 86, 75}, {227, 119, 194}, {23, 190, 207}};
    for (std::size_t k = 0; k < refs.size(); ++k) {
      Series ref{refs[k].label, {}, {}, palette[k % 6], true, false};
      if (refs[k].ok) {  // at the search fidelity ...
        ref.x.push_back(refs[k].raw[1]);
        ref.y.push_back(refs[k].raw[0]);
      }
      if (refs_final && refs_at_final[k].ok) {  // ... and at the final one
        ref.x.push_back(refs_at_final[k].raw[1]);
        ref.y.push_back(refs_at_final[k].raw[0]);
      }
      if (!ref.x.empty()) series.push_back(ref);
    }
    PlotSpec spec;
    spec.title = study.name + ": " + study.objectives[0] + " against " + study.objectives[1];
    spec.x_label = objective_label(study, 1);
    spec.y_label = objective_label(study, 0);
    run.write("front.svg", line_plot_svg(series, spec));
    run.write("front.png", encode_png(line_plot(series, spec)));
  }

  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  summary["status"] = core::to_string(result.status);
  summary["message"] = result.message;
  summary["evaluations"] = result.evaluations;
  summary["cache_hits"] = result.cache_hits;
  summary["cached_evaluations_total"] = cache.size();
  summary["front_size"] = front.size();
  summary["wall_time_s"] = result.wall_time_s;
  run.write_json("summary.json", summary);
  nlohmann::json inputs = {{"study", study.file.string()},
                           {"base_design", study.base_path.string()},
                           {"defect", study.defect_path.string()},
                           {"base_design_toml", design_to_toml(study.base)}};
  run.write_manifest(options.subcommand, inputs,
                     {{"seed", study.fidelity.seeds}, {"threads", options.threads}});
  run.commit();
  return result;
}

}  // namespace fgs::io
