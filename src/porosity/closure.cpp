#include "porosity/closure.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "geometry/local_model.hpp"

namespace fgs::porosity {

using namespace fgs::geometry;

namespace {

/// Composite 4-point Gauss-Legendre nodes and weights on [a, b].
void gauss(double a, double b, int panels, std::vector<double>& x, std::vector<double>& w) {
  static const double xi[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                               0.8611363115940526};
  static const double wi[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                               0.3478548451374538};
  x.clear();
  w.clear();
  const double h = (b - a) / panels;
  for (int p = 0; p < panels; ++p) {
    const double c = a + (p + 0.5) * h;
    for (int q = 0; q < 4; ++q) {
      x.push_back(c + 0.5 * h * xi[q]);
      w.push_back(0.5 * h * wi[q]);
    }
  }
}

/// Quadrature over the envelope: r nodes weighted by 2 pi r dr / area, z nodes weighted by dz / H.
struct Quadrature {
  std::vector<double> r, wr, z, wz;
  bool depends_r = false, depends_z = false;
  Quadrature(const Design& d, int panels) {
    const double R = 0.5 * d.envelope.diameter_mm, Ri = 0.5 * d.envelope.inner_diameter_mm;
    const double H = d.envelope.height_mm;
    const auto fam = d.profile.family;
    depends_r = fam == ProfileFamily::kRadial || fam == ProfileFamily::kAxialRadial;
    depends_z = fam == ProfileFamily::kAxial || fam == ProfileFamily::kAxialRadial;
    const int pr = depends_r ? panels : 1, pz = depends_z ? panels : 1;
    gauss(Ri, R, pr, r, wr);
    const double area = M_PI * (R * R - Ri * Ri);
    for (std::size_t i = 0; i < r.size(); ++i) wr[i] *= 2.0 * M_PI * r[i] / area;
    gauss(0.0, H, pz, z, wz);
    for (double& v : wz) v /= H;
  }
};

template <class T>
T porosity_of(const Design& d, const Params<T>& p, const Quadrature& q, double tpf, double tsf) {
  T solid = T(0.0);
  for (std::size_t i = 0; i < q.r.size(); ++i) {
    T row = T(0.0);
    for (std::size_t k = 0; k < q.z.size(); ++k)
      row += q.wz[k] * local_state(d, p, q.r[i], q.z[k], tpf, tsf).solid_fraction;
    solid += q.wr[i] * row;
  }
  return 1.0 - solid;
}

struct PorosityResidual {
  const Design* design;
  const Quadrature* quad;
  double target;
  template <class T>
  bool operator()(const T* x, T* residual) const {
    Params<T> p = params_of<T>(*design);
    closure_slot(*design, p) = x[0];
    // The TPMS pore / strut fractions only set cell and strut sizes, not the solid fraction.
    residual[0] = porosity_of(*design, p, *quad, 1.0, 1.0) - target;
    return true;
  }
};

double get_slot(const Design& d) {
  Params<double> p = params_of<double>(d);
  return closure_slot(d, p);
}

void set_slot(Design& d, double v) {
  switch (d.closure.variable) {
    case ClosureVariable::kCellSize: d.lattice.cell_mm = v; break;
    case ClosureVariable::kStrutRatio: d.lattice.strut_ratio = v; break;
    case ClosureVariable::kLevel: d.lattice.level = v; break;
    case ClosureVariable::kPoreScale: d.profile.scale = v; break;
    case ClosureVariable::kPoreStart:
      (d.profile.family == ProfileFamily::kRadial ? d.profile.radial : d.profile.axial).start = v;
      break;
    case ClosureVariable::kPoreEnd:
      (d.profile.family == ProfileFamily::kRadial ? d.profile.radial : d.profile.axial).end = v;
      break;
  }
}

/// Smallest pore and strut over the envelope at closure value v (sampled, ends included).
struct Limits {
  double min_pore, min_strut, max_pore;
  bool valid;  ///< the local lattice exists everywhere (gyroid: pore / cell inside its table)
};
Limits limits_at(const Design& base, double v) {
  Design d = base;
  set_slot(d, v);
  double tpf = 1.0, tsf = 1.0;
  const bool tpms_cell = d.lattice.grading == Grading::kCell &&
                         (d.lattice.type == LatticeType::kGyroid || d.lattice.type == LatticeType::kSchwarzP);
  if (tpms_cell) {
    tpf = pore_fraction(d.lattice.type, d.lattice.level);
    tsf = strut_fraction(d.lattice.type, d.lattice.level);
  }
  const Params<double> p = params_of<double>(d);
  const double R = 0.5 * d.envelope.diameter_mm, Ri = 0.5 * d.envelope.inner_diameter_mm;
  const double H = d.envelope.height_mm;
  Limits l{1e300, 1e300, -1e300, true};
  const bool gyroid_strut = d.lattice.grading == Grading::kStrut && d.lattice.type == LatticeType::kGyroid;
  const double qmin = gyroid_table_pore_fractions().back(), qmax = gyroid_table_pore_fractions().front();
  const int n = 65;
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) {
      const auto st = local_state(d, p, Ri + (R - Ri) * a / (n - 1), H * b / (n - 1), tpf, tsf);
      l.min_pore = std::min(l.min_pore, st.pore_mm);
      l.max_pore = std::max(l.max_pore, st.pore_mm);
      l.min_strut = std::min(l.min_strut, st.strut_mm);
      if (gyroid_strut) {
        const double q = st.pore_mm / st.cell_mm;
        l.valid = l.valid && q >= qmin && q <= qmax;
      }
    }
  return l;
}

/// Topological range of the closure variable (where the lattice exists at all).
std::pair<double, double> topological_range(const Design& d) {
  const double eps = 1e-9;
  switch (d.closure.variable) {
    case ClosureVariable::kCellSize: {
      const Limits l = limits_at(d, d.lattice.cell_mm);
      if (d.lattice.type == LatticeType::kGyroid) {
        const double qmin = gyroid_table_pore_fractions().back(), qmax = gyroid_table_pore_fractions().front();
        return {l.max_pore / qmax * (1.0 + 1e-9), l.min_pore / qmin * (1.0 - 1e-9)};
      }
      return {l.max_pore * (1.0 + 1e-6), std::max(50.0 * l.max_pore, 1.0)};
    }
    case ClosureVariable::kStrutRatio: return {1e-4, 0.999};
    case ClosureVariable::kLevel:
      return d.lattice.type == LatticeType::kGyroid ? std::pair{-1.15, 1.15} : std::pair{-0.95, 0.95};
    case ClosureVariable::kPoreScale:
    case ClosureVariable::kPoreStart:
    case ClosureVariable::kPoreEnd: {
      // Pore sizes grow monotonically with the variable; the lattice exists while pore < cell.
      double lo = 1e-6, hi = 100.0 * d.lattice.cell_mm;
      for (int it = 0; it < 80; ++it) {
        const double mid = 0.5 * (lo + hi);
        const double qmax = d.lattice.type == LatticeType::kGyroid ? gyroid_table_pore_fractions().front() : 1.0;
        if (limits_at(d, mid).max_pore < qmax * d.lattice.cell_mm) lo = mid;
        else hi = mid;
      }
      return {1e-6, lo * (1.0 - eps)};
    }
  }
  return {0.0, 1.0};
}

std::string fmt(double v) {
  std::ostringstream out;
  out.precision(6);
  out << v;
  return out.str();
}

}  // namespace

double model_porosity(const Design& design, const ClosureOptions& options) {
  const Quadrature q(design, options.panels);
  return porosity_of(design, params_of<double>(design), q, 1.0, 1.0);
}

namespace {
ClosureResult close_model(const Design& design, const ClosureOptions& options, double target);
}  // namespace

ClosureResult rebuild_solved(const Design& design, double value, double model_offset,
                             const ClosureOptions& options) {
  ClosureResult res;
  res.design = design;
  res.initial_value = get_slot(design);
  res.design.closure.model_offset = model_offset;
  set_slot(res.design, value);
  if (auto v = validate(res.design); !v.ok())
    throw std::invalid_argument("rebuilt closure: " + v.key + " = " + v.value + ": " + v.rule);
  res.value = value;
  res.target_porosity = design.closure.target_porosity;
  res.model_target = res.target_porosity + model_offset;
  res.model_porosity = model_porosity(res.design, options);
  res.status = core::SolveStatus::kConverged;
  res.solved = prepare(res.design);
  return res;
}

core::Violation ClosureOptions::validate() const {
  core::FirstViolation check;
  // Cost grows with panels^2 (4 Gauss points each way per panel); 4096 is far past convergence.
  check.require(panels >= 8 && panels <= 4096, "panels", panels, "must be in [8, 4096]");
  check.require(tolerance > 0.0, "tolerance", tolerance, "must be > 0");
  check.require(max_iterations >= 1, "max_iterations", max_iterations, "must be >= 1");
  check.require(bound_samples >= 4, "bound_samples", bound_samples, "must be >= 4");
  check.require(voxel_mm >= 0.0, "voxel_mm", voxel_mm, "must be >= 0 (0: no voxel check)");
  check.require(voxel_tolerance > 0.0, "voxel_tolerance", voxel_tolerance, "must be > 0");
  check.require(voxel_iterations >= 0, "voxel_iterations", voxel_iterations, "must be >= 0");
  return check.result();
}

ClosureResult close(const Design& design, const ClosureOptions& options) {
  // Options are the caller's code, not user input: a broken rule is a programming error.
  if (const core::Violation v = options.validate(); !v.ok())
    throw std::invalid_argument("ClosureOptions: " + v.text());
  if (auto v = validate(design); !v.ok())
    throw std::invalid_argument("invalid design: " + v.key + " = " + v.value + ": " + v.rule);
  const double target = design.closure.target_porosity;
  ClosureResult res = close_model(design, options, target + design.closure.model_offset);
  res.initial_value = get_slot(design);
  if (options.voxel_mm <= 0.0 || res.status != core::SolveStatus::kConverged) return res;
  // Fixed-point iteration on the model offset; the voxel porosity jumps where strut layers enter or
  // leave the envelope, so the iterate closest to the target is kept.
  auto check = [&](ClosureResult& r) {
    r.voxel_grid = scaffold_grid(r.solved, options.voxel_mm);
    r.voxel_labels.assign(r.voxel_grid.size(), std::uint8_t(core::Label::kVoid));
    voxelize(r.solved, r.voxel_grid, r.voxel_labels);
    r.voxel_porosity = count_labels(r.voxel_labels).porosity();
  };
  check(res);
  ClosureResult current = res;
  for (int it = 0; it < options.voxel_iterations; ++it) {
    if (std::abs(res.voxel_porosity - target) <= options.voxel_tolerance) break;
    Design next = current.design;
    next.closure.model_offset =
        std::clamp(next.closure.model_offset - (current.voxel_porosity - target), -0.05, 0.05);
    const double model_target = target + next.closure.model_offset;
    if (model_target <= 0.0 || model_target >= 1.0) break;
    ClosureResult again = close_model(next, options, model_target);
    if (again.status != core::SolveStatus::kConverged) break;
    check(again);
    again.voxel_corrections = it + 1;
    again.initial_value = res.initial_value;
    current = again;
    if (std::abs(again.voxel_porosity - target) < std::abs(res.voxel_porosity - target)) res = std::move(again);
  }
  return res;
}

namespace {

ClosureResult close_model(const Design& design, const ClosureOptions& options, double model_target) {
  ClosureResult res;
  res.design = design;
  res.target_porosity = design.closure.target_porosity;
  res.model_target = model_target;
  res.initial_value = get_slot(design);
  const double pmin = design.closure.min_pore_mm, smin = design.closure.min_strut_mm;
  const Quadrature quad(design, options.panels);
  auto porosity_at = [&](double v) {
    Design d = design;
    set_slot(d, v);
    return porosity_of(d, params_of<double>(d), quad, 1.0, 1.0);
  };

  // 1. Feasible interval of the variable: sample the topological range, refine the ends by bisection.
  const auto [a, b] = topological_range(design);
  auto feasible = [&](double v, bool* pore_ok, bool* strut_ok) {
    const Limits l = limits_at(design, v);
    *pore_ok = l.min_pore >= pmin;
    *strut_ok = l.min_strut >= smin && l.min_strut > 0.0;
    return *pore_ok && *strut_ok && l.valid;
  };
  const int n = options.bound_samples;
  int first = -1, last = -1;
  bool any_pore = false, any_strut = false;
  std::vector<double> xs(n);
  for (int i = 0; i < n; ++i) {
    xs[i] = a + (b - a) * i / (n - 1);
    bool po, so;
    if (feasible(xs[i], &po, &so)) {
      if (first < 0) first = i;
      last = i;
    }
    any_pore |= po;
    any_strut |= so;
  }
  const char* var = to_string(design.closure.variable);
  if (first < 0) {
    res.status = core::SolveStatus::kInfeasible;
    if (!any_pore) {
      res.infeasible_key = "closure.min_pore_mm";
      res.infeasible_rule = "no value of " + std::string(var) + " gives pores >= " + fmt(pmin) + " mm";
    } else if (!any_strut) {
      res.infeasible_key = "closure.min_strut_mm";
      res.infeasible_rule = "no value of " + std::string(var) + " gives struts >= " + fmt(smin) + " mm";
    } else {
      res.infeasible_key = "closure.min_pore_mm";
      res.infeasible_rule = "pores >= " + fmt(pmin) + " mm and struts >= " + fmt(smin) +
                            " mm cannot hold together for any " + var;
    }
    res.value = res.initial_value;
    res.model_porosity = porosity_at(res.value);
    return res;
  }
  auto refine = [&](double in, double out) {  // in feasible, out infeasible
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (in + out);
      bool po, so;
      if (feasible(mid, &po, &so)) in = mid;
      else out = mid;
    }
    return in;
  };
  double lo = first > 0 ? refine(xs[first], xs[first - 1]) : xs[first];
  double hi = last < n - 1 ? refine(xs[last], xs[last + 1]) : xs[last];
  res.lower_bound = lo;
  res.upper_bound = hi;

  // Which rule binds at each end of the interval (a step outside it).
  auto rule_at = [&](double v_outside, bool at_low_end, std::string* key, std::string* rule) {
    bool po, so;
    feasible(v_outside, &po, &so);
    const double p_edge = porosity_at(at_low_end ? lo : hi);
    const std::string bound = std::string(var) + " = " + fmt(at_low_end ? lo : hi);
    if (!so) {
      *key = "closure.min_strut_mm";
      *rule = "struts >= " + fmt(smin) + " mm limit the porosity to " + fmt(p_edge) + " at " + bound;
    } else if (!po) {
      *key = "closure.min_pore_mm";
      *rule = "pores >= " + fmt(pmin) + " mm limit the porosity to " + fmt(p_edge) + " at " + bound;
    } else {
      *key = "closure.variable";
      *rule = std::string("the lattice ceases to exist beyond ") + bound + " (porosity " + fmt(p_edge) + ")";
    }
  };

  // 2. Reachability: the porosity is monotone in the variable.
  const double p_lo = porosity_at(lo), p_hi = porosity_at(hi);
  const double target = model_target;
  const double pmin_reach = std::min(p_lo, p_hi), pmax_reach = std::max(p_lo, p_hi);
  if (target < pmin_reach - options.tolerance || target > pmax_reach + options.tolerance) {
    const bool need_low_end = (target < pmin_reach) == (p_lo < p_hi);
    const double step = 1e-6 * std::max(1.0, std::abs(need_low_end ? lo : hi));
    const double outside = need_low_end ? lo - step : hi + step;
    res.status = core::SolveStatus::kInfeasible;
    rule_at(outside, need_low_end, &res.infeasible_key, &res.infeasible_rule);
    res.infeasible_rule = "target porosity " + fmt(target) + " unreachable: " + res.infeasible_rule;
    res.value = need_low_end ? lo : hi;
    res.model_porosity = need_low_end ? p_lo : p_hi;
    set_slot(res.design, res.value);
    return res;
  }

  // 3. Ceres: one residual, one bounded parameter. A start already at the target is kept as is, so
  //    a solved design closes to exactly the same geometry.
  double x = std::clamp(res.initial_value, lo, hi);
  if (x == res.initial_value && std::abs(porosity_at(x) - target) <= 1e-11) {
    res.value = x;
    res.model_porosity = porosity_at(x);
    res.ceres_summary = "start value already at the target (no iterations)";
    res.status = core::SolveStatus::kConverged;
    res.solved = prepare(res.design);
    return res;
  }
  ceres::Problem problem;
  auto* cost = new ceres::AutoDiffCostFunction<PorosityResidual, 1, 1>(
      new PorosityResidual{&res.design, &quad, target});
  problem.AddResidualBlock(cost, nullptr, &x);
  problem.SetParameterLowerBound(&x, 0, lo);
  problem.SetParameterUpperBound(&x, 0, hi);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = 1e-16;
  so.gradient_tolerance = 1e-20;
  so.parameter_tolerance = 1e-14;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  res.ceres_summary = summary.BriefReport();
  res.iterations = int(summary.iterations.size());
  res.value = x;
  set_slot(res.design, x);
  res.model_porosity = porosity_at(x);
  if (std::abs(res.model_porosity - target) <= options.tolerance) {
    res.status = core::SolveStatus::kConverged;
    res.solved = prepare(res.design);
  } else {
    res.status = core::SolveStatus::kNotConverged;
  }
  return res;
}

}  // namespace

}  // namespace fgs::porosity
