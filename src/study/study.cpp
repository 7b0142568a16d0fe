#include "study/study.hpp"

#include <algorithm>
#include <cmath>

#include "core/format.hpp"
#include "core/rng.hpp"
#include "core/violation.hpp"
#include "objectives/objective.hpp"
#include "porosity/closure.hpp"

namespace fgs::study {

using geometry::ClosureVariable;
using geometry::Design;
using geometry::ProfileFamily;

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

}  // namespace

search::SearchOptions default_search_options() {
  search::SearchOptions o;
  o.max_evaluations = 60;
  o.xtol_rel = 1e-3;
  o.initial_step = 0.2;
  return o;
}

search::ParetoOptions default_pareto_options(const search::SearchOptions& search) {
  search::ParetoOptions p;
  p.subproblems = 6;
  p.chains = 2;
  p.anchor_tolerance = 1e-3;
  p.anchor_search = p.sweep_search = search;
  p.anchor_search.max_evaluations = 20;
  p.sweep_search.max_evaluations = 10;
  p.seed = search.seed;
  return p;
}

std::vector<std::string> design_keys() {
  std::vector<std::string> keys = kScalarKeys;
  for (const auto& k : kArrayKeys) keys.push_back(k + "[i]");
  return keys;
}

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

std::string variable_key_rule(const Design& base, const std::string& key) {
  Design probe = base;
  if (!field(probe, key) || !relevant(base, key)) {
    std::string all;
    for (const auto& k : design_keys()) all += (all.empty() ? "" : ", ") + k;
    return "a design key of the base design (one of: " + all + ")";
  }
  if (key == closure_key(base)) return "not the closure variable, which the porosity closure solves";
  return "";
}

Study with_seeds_from(Study study, std::uint64_t first) {
  for (Fidelity* f : {&study.fidelity, study.final_fidelity ? &*study.final_fidelity : nullptr})
    if (f)
      for (std::size_t i = 0; i < f->seeds.size(); ++i) f->seeds[i] = first + i;
  return study;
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

std::string objective_rule(const std::string& name) {
  if (objectives::find_objective(name)) return "";
  std::string all;
  for (const auto& n : objectives::objective_names()) all += (all.empty() ? "" : ", ") + n;
  return "a registered objective (" + all + ")";
}

core::Violation Fidelity::seeds_violation() const {
  if (seeds.empty() || seeds.size() > kMaxSeeds)
    return {"seeds", std::to_string(seeds.size()) + " entries",
            "must have between 1 and " + std::to_string(kMaxSeeds) + " entries"};
  for (auto seed : seeds)
    if (seed > core::kMaxSeed) return core::broken("seeds", double(seed), core::in_range_rule(0, double(core::kMaxSeed)));
  return {};
}

core::Violation closure_panels_violation(int panels) {
  porosity::ClosureOptions options;
  options.panels = panels;
  core::Violation v = options.validate();
  if (!v.ok() && v.key == "panels") v.key = "closure_panels";
  return v;
}

std::string lattice_rule(const Fidelity& f, const defect::DefectSpec& defect) {
  if (std::abs(f.fidelity.lattice_mm - defect.mesh.lattice_mm) > 1e-12)
    return "equal to the defect's mesh.lattice_mm (" + core::format_number(defect.mesh.lattice_mm) + ")";
  return "";
}

}  // namespace fgs::study
