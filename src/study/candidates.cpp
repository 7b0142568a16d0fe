#include "study/candidates.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "core/fingerprint.hpp"
#include "evaluate/regeneration.hpp"
#include "evaluate/scaffold_case.hpp"
#include "porosity/closure.hpp"

namespace fgs::study {

DesignEvaluator coupled_evaluator(const defect::DefectSpec& spec) {
  return [&spec](const porosity::ClosureResult& closure, const evaluate::Fidelity& fidelity) {
    evaluate::Evaluation e;
    evaluate::ScaffoldCase c;
    try {
      c = evaluate::build_case(closure, spec);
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
    // A solve that does not converge on one candidate makes that candidate infeasible (the run's
    // status, recorded with the reason and cached like any other outcome); the search goes on.
    return evaluate::run_regeneration(c, ro).evaluation;
  };
}

porosity::ClosureOptions candidate_closure_options(const Study& study) {
  porosity::ClosureOptions o = evaluate::case_closure_options(study.defect);
  o.panels = study.closure_panels;
  return o;
}

Candidate solve_candidate(const geometry::Design& design, const porosity::ClosureOptions& options) {
  Candidate c;
  if (auto v = geometry::validate(design); !v.ok()) {
    c.reason = v.key + ": " + v.value + ": " + v.rule;
    return c;
  }
  auto r = std::make_shared<porosity::ClosureResult>(porosity::close(design, options));
  if (r->status != core::SolveStatus::kConverged) {
    c.reason = "porosity closure " + std::string(core::to_string(r->status)) +
               (r->infeasible_key.empty() ? "" : ": " + r->infeasible_key + ": " + r->infeasible_rule);
    return c;
  }
  std::vector<std::uint8_t>().swap(r->voxel_labels);  // 13 M sites at 0.1 mm; the memo keeps every candidate
  c.closure = std::move(r);
  return c;
}

double ResolvedObjectives::raw(std::size_t i, double minimised) const {
  return objectives::as_minimised(*objectives[i], minimised);
}

std::string ResolvedObjectives::label(std::size_t i) const {
  return objectives[i]->name + " [" + objectives[i]->unit + "]";
}

ResolvedObjectives resolve_objectives(const Study& study) {
  auto find = [](const std::string& name) {
    const auto* o = objectives::find_objective(name);
    if (!o) throw std::invalid_argument("unregistered objective " + name);
    return o;
  };
  ResolvedObjectives r;
  for (const auto& n : study.objectives) r.objectives.push_back(find(n));
  for (const auto& c : study.constraints) r.constraints.push_back(find(c.name));
  return r;
}

Candidate CandidateMemo::get(std::span<const double> x) {
  const std::string key = search::default_key(x);
  {
    std::lock_guard lock(mutex_);
    if (auto it = map_.find(key); it != map_.end()) return it->second;
  }
  Candidate c = solve_candidate(apply_variables(study_, x), candidate_closure_options(study_));
  std::lock_guard lock(mutex_);
  map_.emplace(key, c);
  return c;
}

namespace {

/// Every input besides the design that changes an outcome, as text: the defect's content (not its
/// path, name or description), the objectives, the constraints, the fidelity and the seeds.
std::string context_text(const Study& study, const Fidelity& f) {
  core::Fingerprint t;
  t.add("defect", defect::fingerprint(study.defect).c_str());
  std::string names;
  for (const auto& o : study.objectives) names += o + ",";
  t.add("objectives", names.c_str());
  for (const auto& c : study.constraints) {
    t.add("constraint", c.name.c_str());
    if (c.max) t.add("max", *c.max);
    if (c.min) t.add("min", *c.min);
  }
  const auto& d = f.fidelity;
  t.add("horizon_days", d.horizon_days)
      .add("fe_element_mm", d.fe_element_mm)
      .add("lattice_mm", d.lattice_mm)
      .add("stress_element_mm", d.stress_mm())
      .add("fe_update_every_days", d.fe_update_every_days)
      .add("first_fe_update_day", d.first_fe_update_day)
      .add("between_updates", evaluate::to_string(d.between_updates))
      .add("stimulus", evaluate::to_string(d.stimulus));
  // Only when on: a fixed-interval study keeps the cache lines it had before the option existed.
  if (d.fe_update_tolerance > 0)
    t.add("fe_update_tolerance", d.fe_update_tolerance).add("fe_update_max_days", d.fe_update_max_days);
  std::string seeds;
  for (auto s : f.seeds) seeds += std::to_string(s) + ",";
  t.add("seeds", seeds.c_str());
  return t.text();
}

std::string key_prefix(const Study& study) { return "m" + study.model_version + ":"; }

}  // namespace

std::string study_cache_key(const Study& study, const geometry::Design* solved,
                            std::span<const double> x, const Fidelity& f) {
  const std::string context = context_text(study, f);
  if (solved)
    return key_prefix(study) + "design:" + core::stable_hash128(context + geometry::fingerprint(*solved));
  // An unsolved point: its outcome (the closure's failure) depends on the base design and closure.
  core::Fingerprint t;
  t.add("base", geometry::fingerprint(study.base).c_str())
      .add("closure_panels", study.closure_panels)
      .add("x", search::default_key(x).c_str());
  return key_prefix(study) + "unsolved:" + core::stable_hash128(context + t.text());
}

bool is_foreign_cache_key(const Study& study, const std::string& key) {
  return key.rfind(key_prefix(study), 0) != 0;
}

search::Outcome outcome_without_closure(const Candidate& c) {
  search::Outcome out;
  out.ok = false;
  out.reason = c.reason;
  return out;
}

search::Outcome evaluate_candidate(const Study& study, const ResolvedObjectives& resolved,
                                   const Candidate& c, const Fidelity& f,
                                   const DesignEvaluator& evaluator) {
  if (!c.ok()) return outcome_without_closure(c);
  search::Outcome out;
  // Means over the seeds, summed in seed order (the same numbers whatever the thread count).
  std::vector<double> objective_sum(resolved.objectives.size(), 0.0);
  std::vector<double> constraint_sum(resolved.constraints.size(), 0.0);
  const double n = static_cast<double>(f.seeds.size());
  for (auto seed : f.seeds) {
    evaluate::Fidelity fd = f.fidelity;
    fd.seed = seed;
    const evaluate::Evaluation e = evaluator(*c.closure, fd);
    if (!e.feasible) {
      out.ok = false;
      out.reason = e.infeasible_reason.empty() ? "evaluation infeasible" : e.infeasible_reason;
      return out;
    }
    for (std::size_t i = 0; i < objective_sum.size(); ++i)
      objective_sum[i] += resolved.objectives[i]->compute(e) / n;
    for (std::size_t i = 0; i < constraint_sum.size(); ++i)
      constraint_sum[i] += resolved.constraints[i]->compute(e) / n;
  }
  auto not_computable = [&out](const std::string& name) {
    out.ok = false;
    out.reason = "objective " + name + " is not computable from the evaluation";
    return out;
  };
  for (std::size_t i = 0; i < objective_sum.size(); ++i)
    if (!std::isfinite(objective_sum[i])) return not_computable(resolved.objectives[i]->name);
  for (std::size_t i = 0; i < constraint_sum.size(); ++i)
    if (!std::isfinite(constraint_sum[i])) return not_computable(resolved.constraints[i]->name);
  for (std::size_t i = 0; i < objective_sum.size(); ++i)
    out.objectives.push_back(objectives::as_minimised(*resolved.objectives[i], objective_sum[i]));
  for (std::size_t i = 0; i < study.constraints.size(); ++i) {
    const auto& con = study.constraints[i];
    const double v = constraint_sum[i];
    // Scaled by the bound so COBYLA sees constraints of order one.
    if (con.max) out.constraints.push_back((v - *con.max) / std::max(1.0, std::abs(*con.max)));
    if (con.min) out.constraints.push_back((*con.min - v) / std::max(1.0, std::abs(*con.min)));
  }
  return out;
}

search::Problem make_problem(const Study& study, const ResolvedObjectives& resolved, const Fidelity& f,
                             const DesignEvaluator& evaluator, CandidateMemo& memo) {
  search::Problem p;
  for (const auto& v : study.variables) p.variables.push_back({v.key, v.lower, v.upper});
  p.objective_count = study.objectives.size();
  for (const auto& c : study.constraints) p.constraint_count += (c.max ? 1 : 0) + (c.min ? 1 : 0);
  p.key = [&study, &f, &memo](std::span<const double> x) {
    const Candidate c = memo.get(x);
    return study_cache_key(study, c.solved(), x, f);
  };
  p.evaluate = [&study, &resolved, &f, &evaluator, &memo](std::span<const double> x) {
    return evaluate_candidate(study, resolved, memo.get(x), f, evaluator);
  };
  // Feasibility before cost: the closure (memoised; well under a second with its voxel check,
  // bench/generate) rules out a design that cannot be built at the target porosity before any
  // evaluation is proposed for it.
  p.admissible = [&memo](std::span<const double> x) { return memo.get(x).ok(); };
  return p;
}

}  // namespace fgs::study
