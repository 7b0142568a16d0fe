#pragma once
// Two-objective benchmark problems of the multi-objective literature, all minimised, each with the
// normalisation of its true Pareto front (ideal and nadir) and that front's hypervolume to the
// reference point (1.1, 1.1) in normalised objectives:
//   ZDT1, ZDT2, ZDT3 (Zitzler, Deb & Thiele 2000), n variables in [0, 1],
//     g = 1 + 9 / (n - 1) sum_{i >= 2} x_i, f1 = x1, f2 = g h(f1 / g) with
//     h = 1 - sqrt(r), 1 - r^2, 1 - sqrt(r) - r sin(10 pi f1);
//   DTLZ2 with two objectives (Deb et al. 2002), n variables in [0, 1],
//     g = sum_{i >= 2} (x_i - 0.5)^2, f = (1 + g) (cos(pi x1 / 2), sin(pi x1 / 2));
//   BraninCurrin (Belakaria et al. 2019, as in BoTorch's test problems), x in [0, 1]^2:
//     Branin at (15 x1 - 5, 15 x2) and Currin's exponential function at x.
// Fronts: ZDT1/ZDT2/DTLZ2 exactly; ZDT3 from 10^6 points of its g = 1 curve; BraninCurrin from a
// 8001 x 8001 grid, then the non-dominated set.
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "search/pareto.hpp"

namespace fgs::bench {

struct AnalyticProblem {
  std::string name;
  search::Problem problem;
  search::Normalisation norm;   ///< ideal and nadir of the true front (raw objectives)
  double exact_hypervolume = 0; ///< of the true front, normalised, reference (1.1, 1.1)
  std::vector<search::Point2> front;  ///< sampled true front (raw), for merging
};

inline std::vector<search::Variable> unit_box(int n) {
  std::vector<search::Variable> v;
  for (int i = 0; i < n; ++i) {
    std::string name = std::to_string(i + 1);
    name.insert(name.begin(), 'x');  // (not "x" + ...: GCC 12 warns falsely on that)
    v.push_back({name, 0, 1});
  }
  return v;
}

inline double zdt_h(int kind, double f1, double g) {
  const double r = f1 / g;
  if (kind == 1) return 1 - std::sqrt(r);
  if (kind == 2) return 1 - r * r;
  return 1 - std::sqrt(r) - r * std::sin(10 * std::numbers::pi * f1);
}

inline double branin(double x1, double x2) {
  const double a = 15 * x1 - 5, b = 15 * x2;
  const double pi = std::numbers::pi;
  const double t = b - 5.1 / (4 * pi * pi) * a * a + 5 / pi * a - 6;
  return t * t + 10 * (1 - 1 / (8 * pi)) * std::cos(a) + 10;
}

inline double currin(double x1, double x2) {
  // x2 = 0: exp(-inf) = 0, the factor is 1.
  const double factor = 1 - std::exp(-1 / (2 * x2));
  return factor * (2300 * x1 * x1 * x1 + 1900 * x1 * x1 + 2092 * x1 + 60) /
         (100 * x1 * x1 * x1 + 500 * x1 * x1 + 4 * x1 + 20);
}

/// Ideal, nadir and normalised hypervolume of a sampled front.
inline void set_front(AnalyticProblem& p, std::vector<search::Point2> pts) {
  const auto nd = search::non_dominated(pts);
  p.front.clear();
  for (std::size_t i : nd) p.front.push_back(pts[i]);
  p.norm.ideal = {p.front.front()[0], p.front.back()[1]};
  p.norm.nadir = {p.front.back()[0], p.front.front()[1]};
  std::vector<search::Point2> u;
  for (const auto& q : p.front) u.push_back(p.norm.normalise(q));
  p.exact_hypervolume = search::hypervolume_2d(u, {1.1, 1.1});
}

inline AnalyticProblem zdt(int kind, int n) {
  AnalyticProblem p;
  p.name = std::string("zdt").append(std::to_string(kind)).append("_").append(std::to_string(n));
  p.problem.variables = unit_box(n);
  p.problem.objective_count = 2;
  p.problem.evaluate = [kind, n](std::span<const double> x) {
    double s = 0;
    for (int i = 1; i < n; ++i) s += x[i];
    const double g = 1 + 9 * (n > 1 ? s / (n - 1) : 0.0);
    search::Outcome o;
    o.objectives = {x[0], g * zdt_h(kind, x[0], g)};
    return o;
  };
  if (kind == 3) {
    std::vector<search::Point2> pts;
    const int m = 1000000;
    for (int i = 0; i <= m; ++i) {
      const double f1 = double(i) / m;
      pts.push_back({f1, zdt_h(3, f1, 1)});
    }
    set_front(p, pts);
  } else {
    p.norm.ideal = {0, 0};
    p.norm.nadir = {1, 1};
    p.exact_hypervolume = 1.21 - (kind == 1 ? 1.0 / 3.0 : 2.0 / 3.0);
    for (int i = 0; i <= 1000; ++i) p.front.push_back({i / 1000.0, zdt_h(kind, i / 1000.0, 1)});
  }
  return p;
}

inline AnalyticProblem dtlz2(int n) {
  AnalyticProblem p;
  p.name = std::string("dtlz2_").append(std::to_string(n));
  p.problem.variables = unit_box(n);
  p.problem.objective_count = 2;
  p.problem.evaluate = [n](std::span<const double> x) {
    double g = 0;
    for (int i = 1; i < n; ++i) g += (x[i] - 0.5) * (x[i] - 0.5);
    const double t = std::numbers::pi / 2 * x[0];
    search::Outcome o;
    o.objectives = {(1 + g) * std::cos(t), (1 + g) * std::sin(t)};
    return o;
  };
  p.norm.ideal = {0, 0};
  p.norm.nadir = {1, 1};
  p.exact_hypervolume = 1.21 - std::numbers::pi / 4;  // quarter disc of radius 1 removed
  for (int i = 0; i <= 1000; ++i) {
    const double t = std::numbers::pi / 2 * i / 1000.0;
    p.front.push_back({std::cos(t), std::sin(t)});
  }
  return p;
}

/// Grid intervals per variable of BraninCurrin's reference front.
inline constexpr int kBraninCurrinGrid = 8000;

inline AnalyticProblem branin_currin() {
  AnalyticProblem p;
  p.name = "branin_currin";
  p.problem.variables = unit_box(2);
  p.problem.objective_count = 2;
  p.problem.evaluate = [](std::span<const double> x) {
    search::Outcome o;
    o.objectives = {branin(x[0], x[1]), currin(x[0], x[1])};
    return o;
  };
  // The grid's hypervolume converges only as O(h): to BoTorch's reference point (18, 6) in raw
  // units it is 59.149, 59.280, 59.344, 59.375 at m = 1000, 2000, 4000, 8000 (BoTorch states 59.360,
  // from NSGA-II), so m = 8000 is within about 0.05 % of the limit. Rows are filtered as they
  // come, to keep 6.4e7 points out of memory.
  std::vector<search::Point2> pts, row(kBraninCurrinGrid + 1);
  for (int i = 0; i <= kBraninCurrinGrid; ++i) {
    const double a = double(i) / kBraninCurrinGrid;
    for (int j = 0; j <= kBraninCurrinGrid; ++j) {
      const double b = double(j) / kBraninCurrinGrid;
      row[j] = {branin(a, b), currin(a, b)};
    }
    for (std::size_t k : search::non_dominated(row)) pts.push_back(row[k]);
  }
  set_front(p, pts);
  return p;
}

}  // namespace fgs::bench
