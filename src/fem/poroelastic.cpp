#include "fem/poroelastic.hpp"

#include "core/blas_threads.hpp"
#include "fem/cholmod_analysis.hpp"
#include "fem/elastic_solver.hpp"
#include "fem/hex8.hpp"
#include "fem/target_clones.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <functional>
#include <string>
#include <thread>

#include <omp.h>

namespace fgs::fem {
namespace {

using Index = std::ptrdiff_t;

/// Reference hex8 data for the unit cube (from hex8.hpp), row-major copies for the element loops;
/// scaled by h (stiffness) and h^2 (divergence integral).
struct UnitHex {
  std::array<double, 24 * 24> k_lambda{};  ///< integral of B^T m m^T B
  std::array<double, 24 * 24> k_mu{};      ///< integral of B^T diag(2,2,2,1,1,1) B (engineering shears)
  std::array<double, 24> div{};            ///< integral of dN_a/dx_c, entry 3a + c
};

UnitHex make_unit_hex() {
  UnitHex u;
  const auto& kl = hex8::unit_lambda_stiffness();
  const auto& km = hex8::unit_mu_stiffness();
  const auto dv = hex8::divergence_vector(1.0);
  for (int r = 0; r < 24; ++r) {
    u.div[std::size_t(r)] = dv[r];
    for (int c = 0; c < 24; ++c) {
      u.k_lambda[std::size_t(r) * 24 + std::size_t(c)] = kl(r, c);
      u.k_mu[std::size_t(r) * 24 + std::size_t(c)] = km(r, c);
    }
  }
  return u;
}

const UnitHex& unit_hex() {
  static const UnitHex u = make_unit_hex();
  return u;
}

// fe = (cl K_lambda + cm K_mu) ue - gp div, the displacement rows of one element. Column by column (K is
// symmetric, so a row of the row-major copy is a column) with four partial sums, so the products
// vectorise instead of forming 48 dependent dot-product chains.
FGS_CLONES void element_force(const double* ue, double cl, double cm, double gp, double* fe) {
  const UnitHex& uh = unit_hex();
  double tl[4][24], tm[4][24];
  for (int j = 0; j < 4; ++j)
    for (int r = 0; r < 24; ++r) tl[j][r] = tm[j][r] = 0.0;
  for (int s = 0; s < 24; s += 4)
    for (int j = 0; j < 4; ++j) {
      const double v = ue[s + j];
      const double* kl = &uh.k_lambda[std::size_t(s + j) * 24];
      const double* km = &uh.k_mu[std::size_t(s + j) * 24];
      for (int r = 0; r < 24; ++r) {
        tl[j][r] += kl[r] * v;
        tm[j][r] += km[r] * v;
      }
    }
  for (int r = 0; r < 24; ++r)
    fe[r] = cl * ((tl[0][r] + tl[1][r]) + (tl[2][r] + tl[3][r])) + cm * ((tm[0][r] + tm[1][r]) + (tm[2][r] + tm[3][r])) -
            gp * uh.div[std::size_t(r)];
}

constexpr std::size_t kDotBlock = 8192;

/// Dot product with a fixed blocking, so the sum does not depend on the thread count.
double dot(const std::vector<double>& a, const std::vector<double>& b) {
  const std::size_t n = a.size();
  const std::size_t nb = (n + kDotBlock - 1) / kDotBlock;
  std::vector<double> part(nb, 0.0);
#pragma omp parallel for schedule(static)
  for (std::size_t blk = 0; blk < nb; ++blk) {
    const std::size_t lo = blk * kDotBlock, hi = std::min(n, lo + kDotBlock);
    double s = 0.0;
    for (std::size_t i = lo; i < hi; ++i) s += a[i] * b[i];
    part[blk] = s;
  }
  double s = 0.0;
  for (double v : part) s += v;
  return s;
}


}  // namespace

core::Violation PoroelasticOptions::validate() const {
  core::FirstViolation check;
  check.require(relative_tolerance > 0.0 && relative_tolerance < 1.0, "relative_tolerance", relative_tolerance,
                "must be in (0, 1)");
  check.require(preconditioner_max_poisson >= 0.0 && preconditioner_max_poisson < 0.5,
                "preconditioner_max_poisson", preconditioner_max_poisson, "must be in [0, 0.5)");
  check.require(schur_scale > 0.0 && std::isfinite(schur_scale), "schur_scale", schur_scale, "must be positive");
  check.require(max_iterations > 0, "max_iterations", max_iterations, "must be positive");
  check.add(multigrid.validate(), "multigrid");
  return check.result();
}

using Cholmod = Eigen::CholmodDecomposition<Eigen::SparseMatrix<double>, Eigen::Lower>;

/// The MINRES preconditioner of a stepper: the displacement block's multigrid hierarchy (or Jacobi
/// diagonal) and the pressure block's factor. PoroelasticSequence hands it to the stepper of the next
/// problem, which either uses it as it is (numeric reuse) or rebuilds it, keeping the pressure factor's
/// symbolic analysis (fill-reducing ordering, supernodes) while the matrix pattern is unchanged.
struct PoroPreconditioner {
  std::vector<double> inv_kdiag;
  std::unique_ptr<ElasticSolver> mg;
  std::unique_ptr<Eigen::IncompleteCholesky<double, Eigen::Lower>> pic;
  std::unique_ptr<Cholmod> pchol;
  double dt = -1.0;            // step length the numeric part was built for; -1: to be built
  std::size_t nu = 0, np = 0;  // unknowns it was built for
  std::vector<int> outer, inner;  // pattern of the matrix pchol analysed (CSC, lower triangle)
  std::uint64_t built_by = 0;     // id of the stepper that built the numeric part (0: none)
  int builds = 0, analyses = 0;   // numeric builds and symbolic analyses so far
  // Drops the numeric part; pchol stays as the holder of its symbolic analysis.
  void invalidate() {
    dt = -1.0;
    built_by = 0;
    mg.reset();
    pic.reset();
    inv_kdiag.clear();
  }
};

// Ids of steppers (PoroPreconditioner::built_by), unique within the process.
std::uint64_t next_stepper_id() {
  static std::atomic<std::uint64_t> next{1};
  return next++;
}

struct PoroelasticStepper::Impl {
  PoroelasticProblem prob;
  PoroelasticOptions opt;
  core::Grid3 g;
  std::size_t nn = 0, ne = 0;
  double h = 0.0;

  std::vector<char> active;        // per element
  std::vector<double> lam, mu;     // per element [MPa]
  std::vector<double> alpha_h2;    // per element alpha * h^2
  std::vector<Index> map;          // full dof -> reduced index, -1 fixed / inactive
  std::vector<Index> red_ptr, red_list;  // reduced index -> full dofs (CSR)
  std::size_t nu = 0;

  std::vector<Index> pidx;         // element -> pressure dof or -1
  std::vector<std::size_t> pel;    // pressure dof -> element
  std::size_t np = 0;
  std::vector<double> s_diag;      // V / M per pressure dof
  std::vector<std::array<Index, 6>> nb;        // neighbour pressure dofs (-x,+x,-y,+y,-z,+z), -1 none
  std::vector<std::array<double, 6>> t_flow;   // face transmissibility k_f h (interior faces)
  std::vector<std::array<char, 6>> drained_face;
  std::vector<double> tb_flow;                 // drained-boundary sum (to p = 0)
  std::vector<double> d_schur;                 // alpha^2 V / (lambda + 2 mu)

  std::array<std::vector<std::size_t>, 8> colour;  // elements per colour (active only)

  std::vector<double> u, p;        // state: full displacement, pressure per element
  // BDF2 history: the fluid content G^T u + S p per pressure dof before the current state, and the
  // length of the step that led to the current state (0: no step yet).
  std::vector<double> content_before;
  double dt_before = 0.0;
  double dt_matrix = 0.0;  // the step length of the last step's matrix (backward Euler's form)
  int last_iter = 0;
  double last_res = 0.0;

  // Direct solver cache.
  double cached_dt = -1.0;
  std::unique_ptr<Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower>> ldlt;
  // MINRES preconditioner (shared with the steppers of later problems by PoroelasticSequence).
  std::shared_ptr<PoroPreconditioner> pc = std::make_shared<PoroPreconditioner>();
  std::uint64_t id = next_stepper_id();
  // Work vectors of apply() and precondition() (full displacement, pressure); not for concurrent use.
  mutable std::vector<double> work_u, work_y;
  std::vector<double> lam_pc;      // per element: lambda of the preconditioner's displacement block

  std::array<std::size_t, 8> element_nodes(std::size_t e) const {
    const int i = int(e % std::size_t(g.nx));
    const int j = int((e / std::size_t(g.nx)) % std::size_t(g.ny));
    const int k = int(e / (std::size_t(g.nx) * std::size_t(g.ny)));
    std::array<std::size_t, 8> n{};
    for (int a = 0; a < 8; ++a) n[a] = node_index(g, i + (a & 1), j + ((a >> 1) & 1), k + ((a >> 2) & 1));
    return n;
  }

  bool use_direct() const {
    if (opt.linear_solver == PoroLinearSolver::kDirect) return true;
    if (opt.linear_solver == PoroLinearSolver::kMinres) return false;
    return nu + np <= opt.direct_max_dofs;
  }

  void setup(const std::vector<std::vector<std::size_t>>& ties);
  void apply(const std::vector<double>& x, std::vector<double>& y, double dt) const;
  void gtu(const std::vector<double>& ufull, std::vector<double>& out) const;
  double gtu_row(std::size_t i, const double* ufull) const;  // (G^T u)_i, u full size
  double a_row(std::size_t i, const double* pv, double dt) const;  // (A p)_i
  void expand(const std::vector<double>& x, std::vector<double>& ufull) const;
  void restrict_add(const std::vector<double>& ufull, std::vector<double>& y) const;
  double reduced_sum(std::size_t r, const double* ufull) const;  // sum of full dof values tied to reduced dof r
  bool second_core_free() const;
  std::vector<double> schur_weights(const std::vector<double>& lam_e, double scale) const;
  std::vector<Eigen::Triplet<double, int>> a_triplets(double dt, const std::vector<double>& diagonal_term) const;
  double a_diag(std::size_t i, double dt) const;
  void factor_direct(double dt);
  void build_preconditioner(double dt);
  void build_pressure_block(double dt);
  Eigen::SparseMatrix<double> coupling_matrix() const;
  Eigen::SparseMatrix<double> sparse_schur_matrix(const std::vector<double>& w, double dt) const;
  Eigen::SparseMatrix<double> sparse_schur_reference(const std::vector<double>& w, double dt) const;
  std::vector<double> stiffness_diagonal(const std::vector<double>& lam_e) const;
  void precondition(const std::vector<double>& r, std::vector<double>& z) const;
  core::SolveStatus minres(const std::vector<double>& b, std::vector<double>& x, double dt);
};

void PoroelasticStepper::Impl::setup(const std::vector<std::vector<std::size_t>>& ties) {
  g = prob.solid.grid;
  h = g.h;
  nn = num_nodes(g);
  ne = g.size();
  const auto& s = prob.solid;
  auto bad_size = [&](const char* key, std::size_t got, std::size_t want) {
    if (got != want)
      throw core::InputError("PoroelasticProblem", key, std::to_string(got),
                             "must have " + std::to_string(want) + " entries");
  };
  if (g.nx <= 0 || g.ny <= 0 || g.nz <= 0 || !(h > 0.0))
    throw core::InputError("PoroelasticProblem", "solid.grid", "", "needs positive extents and h");
  bad_size("solid.youngs_MPa", s.youngs_MPa.size(), ne);
  bad_size("solid.poisson", s.poisson.size(), ne);
  bad_size("solid.fixed", s.fixed.size(), nn);
  bad_size("solid.force_N", s.force_N.size(), 3 * nn);
  bad_size("permeability_mm4_per_Ns", prob.permeability_mm4_per_Ns.size(), ne);
  bad_size("biot_alpha", prob.biot_alpha.size(), ne);
  bad_size("storage_per_MPa", prob.storage_per_MPa.size(), ne);
  bad_size("porosity", prob.porosity.size(), ne);
  bad_size("drained", prob.drained.size(), nn);

  active.assign(ne, 0);
  lam.assign(ne, 0.0);
  mu.assign(ne, 0.0);
  alpha_h2.assign(ne, 0.0);
  std::vector<char> node_active(nn, 0);
  for (std::size_t e = 0; e < ne; ++e) {
    const double E = s.youngs_MPa[e], nu_ = s.poisson[e];
    if (!(E > 0.0)) continue;
    if (!(nu_ >= 0.0 && nu_ < 0.5))
      throw core::InputError("PoroelasticProblem", "solid.poisson", std::to_string(nu_), "must be in [0, 0.5)");
    active[e] = 1;
    lam[e] = E * nu_ / ((1.0 + nu_) * (1.0 - 2.0 * nu_));
    mu[e] = E / (2.0 * (1.0 + nu_));
    for (auto n : element_nodes(e)) node_active[n] = 1;
  }
  // Displacement dof numbering with ties.
  std::vector<Index> parent(3 * nn, -1);
  for (const auto& group : ties) {
    if (group.empty()) continue;
    for (auto d : group) {
      if (d >= 3 * nn || !node_active[d / 3] || (s.fixed[d / 3] >> (d % 3)) & 1)
        throw core::InputError("PoroelasticStepper", "ties", std::to_string(d), "tied dofs must be free");
    }
    for (auto d : group)
      if (d != group[0]) parent[d] = Index(group[0]);
  }
  map.assign(3 * nn, -1);
  nu = 0;
  for (std::size_t d = 0; d < 3 * nn; ++d) {
    if (!node_active[d / 3] || ((s.fixed[d / 3] >> (d % 3)) & 1) || parent[d] >= 0) continue;
    map[d] = Index(nu++);
  }
  for (std::size_t d = 0; d < 3 * nn; ++d)
    if (parent[d] >= 0) map[d] = map[std::size_t(parent[d])];
  red_ptr.assign(nu + 1, 0);
  for (std::size_t d = 0; d < 3 * nn; ++d)
    if (map[d] >= 0) ++red_ptr[std::size_t(map[d]) + 1];
  for (std::size_t r = 0; r < nu; ++r) red_ptr[r + 1] += red_ptr[r];
  red_list.assign(std::size_t(red_ptr[nu]), 0);
  {
    std::vector<Index> fill(red_ptr.begin(), red_ptr.end() - 1);
    for (std::size_t d = 0; d < 3 * nn; ++d)
      if (map[d] >= 0) red_list[std::size_t(fill[std::size_t(map[d])]++)] = Index(d);
  }

  // Pressure dofs: active elements carrying fluid.
  pidx.assign(ne, -1);
  pel.clear();
  for (std::size_t e = 0; e < ne; ++e) {
    if (!active[e]) continue;
    const double k = prob.permeability_mm4_per_Ns[e], a = prob.biot_alpha[e], st = prob.storage_per_MPa[e];
    if (!(k >= 0.0) || !(a >= 0.0 && a <= 1.0) || !(st >= 0.0))
      throw core::InputError("PoroelasticProblem", "fluid properties", "element " + std::to_string(e),
                             "need k >= 0, alpha in [0, 1], storage >= 0");
    if (k > 0.0 || a > 0.0 || st > 0.0) {
      pidx[e] = Index(pel.size());
      pel.push_back(e);
      alpha_h2[e] = a * h * h;
    }
  }
  np = pel.size();
  const double vol = h * h * h;
  s_diag.assign(np, 0.0);
  d_schur.assign(np, 0.0);
  nb.assign(np, {-1, -1, -1, -1, -1, -1});
  t_flow.assign(np, {});
  drained_face.assign(np, {});
  tb_flow.assign(np, 0.0);
  auto harm = [](double a, double b) { return (a > 0.0 && b > 0.0) ? 2.0 * a * b / (a + b) : 0.0; };
  for (std::size_t i = 0; i < np; ++i) {
    const std::size_t e = pel[i];
    const int ei = int(e % std::size_t(g.nx));
    const int ej = int((e / std::size_t(g.nx)) % std::size_t(g.ny));
    const int ek = int(e / (std::size_t(g.nx) * std::size_t(g.ny)));
    const double a = prob.biot_alpha[e];
    s_diag[i] = vol * prob.storage_per_MPa[e];
    d_schur[i] = a * a * vol / (lam[e] + 2.0 * mu[e]);
    const double ke = prob.permeability_mm4_per_Ns[e];
    for (int f = 0; f < 6; ++f) {
      const int d = f / 2, side = f % 2;
      int c[3] = {ei, ej, ek};
      c[d] += side ? 1 : -1;
      const int ext[3] = {g.nx, g.ny, g.nz};
      Index j = -1;
      if (c[d] >= 0 && c[d] < ext[d]) j = pidx[g.index(c[0], c[1], c[2])];
      if (j >= 0) {
        const std::size_t e2 = pel[std::size_t(j)];
        nb[i][f] = j;
        t_flow[i][f] = harm(ke, prob.permeability_mm4_per_Ns[e2]) * h;
        continue;
      }
      // Boundary face of the fluid domain: drained when it borders void (or the grid's edge) and its four
      // nodes are drained; a face against an impermeable solid (strut, plate) never drains.
      const bool into_void = !(c[d] >= 0 && c[d] < ext[d]) || !active[g.index(c[0], c[1], c[2])];
      bool all = into_void;
      for (int a2 = 0; a2 < 8 && all; ++a2) {
        const int b[3] = {a2 & 1, (a2 >> 1) & 1, (a2 >> 2) & 1};
        if (b[d] != side) continue;
        all = prob.drained[node_index(g, ei + b[0], ej + b[1], ek + b[2])] != 0;
      }
      if (all) {
        drained_face[i][f] = 1;
        tb_flow[i] += 2.0 * ke * h;
      }
    }
  }
  for (auto& c : colour) c.clear();
  for (std::size_t e = 0; e < ne; ++e) {
    if (!active[e]) continue;
    const int i = int(e % std::size_t(g.nx));
    const int j = int((e / std::size_t(g.nx)) % std::size_t(g.ny));
    const int k = int(e / (std::size_t(g.nx) * std::size_t(g.ny)));
    colour[(i & 1) | ((j & 1) << 1) | ((k & 1) << 2)].push_back(e);
  }
  u.assign(3 * nn, 0.0);
  p.assign(ne, 0.0);
}

void PoroelasticStepper::Impl::expand(const std::vector<double>& x, std::vector<double>& ufull) const {
  ufull.assign(3 * nn, 0.0);
#pragma omp parallel for schedule(static)
  for (Index d = 0; d < Index(3 * nn); ++d)
    if (map[std::size_t(d)] >= 0) ufull[std::size_t(d)] = x[std::size_t(map[std::size_t(d)])];
}

void PoroelasticStepper::Impl::restrict_add(const std::vector<double>& ufull, std::vector<double>& y) const {
#pragma omp parallel for schedule(static)
  for (Index r = 0; r < Index(nu); ++r) y[std::size_t(r)] += reduced_sum(std::size_t(r), ufull.data());
}

double PoroelasticStepper::Impl::reduced_sum(std::size_t r, const double* ufull) const {
  double s = 0.0;
  for (Index q = red_ptr[r]; q < red_ptr[r + 1]; ++q) s += ufull[std::size_t(red_list[std::size_t(q)])];
  return s;
}

// With a second core idle (more than one OpenMP thread, not inside a parallel region, where a study's
// other candidates hold the cores), independent preconditioner work may take it.
bool PoroelasticStepper::Impl::second_core_free() const {
  return opt.overlap_pressure_solve && omp_get_max_threads() > 1 && !omp_in_parallel();
}

void PoroelasticStepper::Impl::gtu(const std::vector<double>& ufull, std::vector<double>& out) const {
  out.assign(np, 0.0);
#pragma omp parallel for schedule(static)
  for (Index i = 0; i < Index(np); ++i) out[std::size_t(i)] = gtu_row(std::size_t(i), ufull.data());
}

double PoroelasticStepper::Impl::gtu_row(std::size_t i, const double* ufull) const {
  const auto& uh = unit_hex();
  const std::size_t e = pel[i];
  const auto n = element_nodes(e);
  double s = 0.0;
  for (int a = 0; a < 8; ++a)
    for (int c = 0; c < 3; ++c) s += uh.div[3 * a + c] * ufull[3 * n[a] + c];
  return alpha_h2[e] * s;
}

double PoroelasticStepper::Impl::a_row(std::size_t i, const double* pv, double dt) const {
  double s = a_diag(i, dt) * pv[i];
  for (int f = 0; f < 6; ++f) {
    const Index j = nb[i][f];
    if (j >= 0) s -= dt * t_flow[i][f] * pv[std::size_t(j)];
  }
  return s;
}

double PoroelasticStepper::Impl::a_diag(std::size_t i, double dt) const {
  double d = s_diag[i] + dt * tb_flow[i];
  for (int f = 0; f < 6; ++f) d += dt * t_flow[i][f];
  return d;
}

/// y = [K u - G p; -G^T u - A p] for x = [u (reduced); p (pressure dofs)].
void PoroelasticStepper::Impl::apply(const std::vector<double>& x, std::vector<double>& y, double dt) const {
  // One parallel region (a product is short: the thread wake-ups of a region per loop were a sizeable
  // part of it); every entry is computed as in expand, the colour loops, restrict_add, a_row and gtu_row.
  std::vector<double>& ufull = work_u;
  std::vector<double>& yfull = work_y;
  const Index ndof = Index(3 * nn);
  ufull.resize(3 * nn);
  yfull.resize(3 * nn);
  y.resize(nu + np);
#pragma omp parallel
  {
#pragma omp for schedule(static)
    for (Index d = 0; d < ndof; ++d) {
      const Index r = map[std::size_t(d)];
      ufull[std::size_t(d)] = r >= 0 ? x[std::size_t(r)] : 0.0;
      yfull[std::size_t(d)] = 0.0;
    }
    for (const auto& elems : colour) {
#pragma omp for schedule(static)
      for (Index q = 0; q < Index(elems.size()); ++q) {
        const std::size_t e = elems[std::size_t(q)];
        const auto n = element_nodes(e);
        double ue[24], fe[24];
        for (int a = 0; a < 8; ++a)
          for (int c = 0; c < 3; ++c) ue[3 * a + c] = ufull[3 * n[a] + c];
        const double gp = pidx[e] >= 0 ? alpha_h2[e] * x[nu + std::size_t(pidx[e])] : 0.0;
        element_force(ue, lam[e] * h, mu[e] * h, gp, fe);
        for (int a = 0; a < 8; ++a)
          for (int c = 0; c < 3; ++c) yfull[3 * n[a] + c] += fe[3 * a + c];
      }
    }
#pragma omp for schedule(static) nowait
    for (Index r = 0; r < Index(nu); ++r) y[std::size_t(r)] = 0.0 + reduced_sum(std::size_t(r), yfull.data());
    const double* pv = x.data() + nu;
#pragma omp for schedule(static)
    for (Index i = 0; i < Index(np); ++i)
      y[nu + std::size_t(i)] = -gtu_row(std::size_t(i), ufull.data()) - a_row(std::size_t(i), pv, dt);
  }
}

void PoroelasticStepper::Impl::factor_direct(double dt) {
  const auto& uh = unit_hex();
  std::vector<Eigen::Triplet<double, int>> trip;
  trip.reserve(ne * 300 + np * 8);
  for (std::size_t e = 0; e < ne; ++e) {
    if (!active[e]) continue;
    const auto n = element_nodes(e);
    Index rows[24];
    for (int a = 0; a < 8; ++a)
      for (int c = 0; c < 3; ++c) rows[3 * a + c] = map[3 * n[a] + c];
    const double cl = lam[e] * h, cm = mu[e] * h;
    for (int r = 0; r < 24; ++r) {
      if (rows[r] < 0) continue;
      for (int s = 0; s < 24; ++s) {
        if (rows[s] < 0 || rows[s] > rows[r]) continue;  // lower triangle
        const double v = cl * uh.k_lambda[std::size_t(r) * 24 + s] + cm * uh.k_mu[std::size_t(r) * 24 + s];
        trip.emplace_back(int(rows[r]), int(rows[s]), v);
      }
      if (pidx[e] >= 0)
        trip.emplace_back(int(nu) + int(pidx[e]), int(rows[r]), -alpha_h2[e] * uh.div[r]);
    }
  }
  for (std::size_t i = 0; i < np; ++i) {
    trip.emplace_back(int(nu + i), int(nu + i), -a_diag(i, dt));
    for (int f = 0; f < 6; ++f) {
      const Index j = nb[i][f];
      if (j >= 0 && std::size_t(j) < i)
        trip.emplace_back(int(nu + i), int(nu + std::size_t(j)), dt * t_flow[i][f]);
    }
  }
  Eigen::SparseMatrix<double> m(int(nu + np), int(nu + np));
  m.setFromTriplets(trip.begin(), trip.end());
  ldlt = std::make_unique<Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower>>();
  ldlt->compute(m);
  cached_dt = dt;
}

void PoroelasticStepper::Impl::build_preconditioner(double dt) {
  PoroPreconditioner& P = *pc;
  if (P.dt == dt && P.nu == nu && P.np == np) return;  // built for this step length (or reused as is)
  const double cap = opt.preconditioner_max_poisson;
  // The drained displacement block (cap 0) of this stepper's problem does not depend on dt.
  const bool keep_block = cap == 0.0 && P.built_by == id;
  std::unique_ptr<ElasticSolver> mg_kept;
  std::vector<double> inv_kdiag_kept;
  if (keep_block) mg_kept = std::move(P.mg), inv_kdiag_kept = std::move(P.inv_kdiag);
  P.invalidate();
  P.mg = std::move(mg_kept);
  P.inv_kdiag = std::move(inv_kdiag_kept);
  ++P.builds;
  lam_pc = lam;
  ElasticProblem stiff;
  if (cap > 0.0) {
    // Stiffened (towards undrained) moduli for the preconditioner; the Schur term follows them.
    const double vol = h * h * h;
    stiff = prob.solid;
    for (std::size_t i = 0; i < np; ++i) {
      const std::size_t e = pel[i];
      const double a = prob.biot_alpha[e];
      const double lam_cap = 2.0 * cap / (1.0 - 2.0 * cap) * mu[e];
      const double lam_new = std::max(lam[e], std::min(lam_cap, lam[e] + a * a * vol / a_diag(i, dt)));
      stiff.youngs_MPa[e] = float(mu[e] * (3.0 * lam_new + 2.0 * mu[e]) / (lam_new + mu[e]));
      stiff.poisson[e] = float(lam_new / (2.0 * (lam_new + mu[e])));
      d_schur[i] = a * a * vol / (lam_new + 2.0 * mu[e]);
      lam_pc[e] = lam_new;
    }
  }
  const bool build_multigrid = opt.mechanics == PoroMechanicsPreconditioner::kMultigrid && !P.mg;
  auto displacement_block = [&] {
    if (build_multigrid) P.mg = std::make_unique<ElasticSolver>(cap > 0.0 ? stiff : prob.solid, opt.multigrid);
    if (opt.mechanics == PoroMechanicsPreconditioner::kJacobi && P.inv_kdiag.size() != nu) {
      P.inv_kdiag = stiffness_diagonal(lam);
      for (auto& v : P.inv_kdiag) v = 1.0 / v;
    }
  };
  // The two blocks are independent: with a second core the pressure block's assembly and factor
  // (sequential) are made on a thread of their own while the multigrid hierarchy is built. Same
  // numbers either way.
  if (build_multigrid && np > 0 && second_core_free()) {
    std::exception_ptr failed;
    std::thread side([&] {
      try {
        build_pressure_block(dt);
      } catch (...) {
        failed = std::current_exception();
      }
    });
    try {
      displacement_block();
    } catch (...) {
      side.join();
      throw;
    }
    side.join();
    if (failed) std::rethrow_exception(failed);
  } else {
    displacement_block();
    build_pressure_block(dt);
  }
  P.dt = dt;
  P.nu = nu;
  P.np = np;
  P.built_by = id;
}

/// The pressure block of the MINRES preconditioner: A (= S + dt H) plus the Schur term of the chosen
/// approximation, factored.
void PoroelasticStepper::Impl::build_pressure_block(double dt) {
  PoroPreconditioner& P = *pc;
  // Pressure block: A (= S + dt H) plus the Schur term of the chosen approximation.
  PoroSchurApproximation schur = opt.schur;
  if (schur == PoroSchurApproximation::kSparse && np > opt.sparse_schur_max_pressure_dofs)
    schur = PoroSchurApproximation::kJacobiDiagonal;
  const bool sparse = schur == PoroSchurApproximation::kSparse || schur == PoroSchurApproximation::kSparseIncomplete;
  Eigen::SparseMatrix<double> m(static_cast<int>(np), static_cast<int>(np));
  if (sparse && np > 0) {
    // G^T diag(K')^-1 G with K' the preconditioner's displacement block (stiffened moduli), scaled.
    m = sparse_schur_matrix(schur_weights(lam_pc, opt.schur_scale), dt);
  } else {
    if (schur == PoroSchurApproximation::kJacobiDiagonal && np > 0) {
      // The diagonal of G^T diag(K')^-1 G.
      const std::vector<double> w = schur_weights(lam_pc, 1.0);
      const Eigen::SparseMatrix<double> gm = coupling_matrix();
      for (Index i = 0; i < gm.outerSize(); ++i) {
        double sum = 0.0;
        for (Eigen::SparseMatrix<double>::InnerIterator it(gm, i); it; ++it)
          sum += it.value() * it.value() * w[std::size_t(it.row())];
        d_schur[std::size_t(i)] = sum;
      }
    }
    const auto trip = a_triplets(dt, d_schur);
    m.setFromTriplets(trip.begin(), trip.end());
  }
  m.makeCompressed();
  bool factored = false;
  if (schur == PoroSchurApproximation::kSparse && np > 0) {
    core::use_single_threaded_blas();
    // The ordering and supernodes depend on the pattern only: a new analysis only for a new pattern
    // (the numeric factor is then the same as after a fresh analysis).
    const int* op = m.outerIndexPtr();
    const int* ip = m.innerIndexPtr();
    const bool same = P.pchol && P.outer.size() == std::size_t(m.outerSize()) + 1 &&
                      P.inner.size() == std::size_t(m.nonZeros()) && std::equal(P.outer.begin(), P.outer.end(), op) &&
                      std::equal(P.inner.begin(), P.inner.end(), ip);
    if (!same) {
      P.pchol = std::make_unique<Cholmod>();
      P.pchol->setMode(Eigen::CholmodSupernodalLLt);
      analyse_pattern(*P.pchol, m);
      P.outer.assign(op, op + m.outerSize() + 1);
      P.inner.assign(ip, ip + m.nonZeros());
      ++P.analyses;
    }
    P.pchol->factorize(m);
    factored = P.pchol->info() == Eigen::Success;  // else not positive definite in floating point
  }
  if (!factored) {
    P.pchol.reset();
    P.outer.clear();
    P.inner.clear();
    P.pic = std::make_unique<Eigen::IncompleteCholesky<double, Eigen::Lower>>();
    P.pic->compute(m);
  }
}

/// Diagonal of the displacement stiffness on the reduced dofs for per-element lambda `lam_e` (mu as is).
std::vector<double> PoroelasticStepper::Impl::stiffness_diagonal(const std::vector<double>& lam_e) const {
  const auto& uh = unit_hex();
  std::vector<double> dfull(3 * nn, 0.0);
  for (const auto& elems : colour) {
#pragma omp parallel for schedule(static)
    for (Index q = 0; q < Index(elems.size()); ++q) {
      const std::size_t e = elems[std::size_t(q)];
      const auto n = element_nodes(e);
      for (int a = 0; a < 8; ++a)
        for (int c = 0; c < 3; ++c) {
          const int r = 3 * a + c;
          dfull[3 * n[a] + c] +=
              h * (lam_e[e] * uh.k_lambda[std::size_t(r) * 25] + mu[e] * uh.k_mu[std::size_t(r) * 25]);
        }
    }
  }
  std::vector<double> d(nu, 0.0);
  restrict_add(dfull, d);
  return d;
}

/// The lower triangle of A = S + dt H with `diagonal_term` added to its diagonal, as triplets.
std::vector<Eigen::Triplet<double, int>> PoroelasticStepper::Impl::a_triplets(double dt,
                                                                        const std::vector<double>& diagonal_term) const {
  std::vector<Eigen::Triplet<double, int>> trip;
  trip.reserve(np * 4);
  for (std::size_t i = 0; i < np; ++i) {
    trip.emplace_back(int(i), int(i), a_diag(i, dt) + diagonal_term[i]);
    for (int f = 0; f < 6; ++f) {
      const Index j = nb[i][f];
      if (j >= 0 && std::size_t(j) < i) trip.emplace_back(int(i), int(j), -dt * t_flow[i][f]);
    }
  }
  return trip;
}

/// scale / K_rr for the displacement stiffness diagonal K with per-element lambda `lam_e` (0 where K_rr
/// is 0): the weights of the Schur term G^T diag(w) G.
std::vector<double> PoroelasticStepper::Impl::schur_weights(const std::vector<double>& lam_e, double scale) const {
  const std::vector<double> kd = stiffness_diagonal(lam_e);
  std::vector<double> w(nu);
  for (std::size_t r = 0; r < nu; ++r) w[r] = (kd[r] > 0.0 ? 1.0 / kd[r] : 0.0) * scale;
  return w;
}

/// The coupling matrix G (reduced displacement dofs x pressure dofs), G_{r,i} = alpha h^2 int div N_r.
Eigen::SparseMatrix<double> PoroelasticStepper::Impl::coupling_matrix() const {
  const auto& uh = unit_hex();
  std::vector<Eigen::Triplet<double, int>> trip;
  trip.reserve(np * 24);
  for (std::size_t i = 0; i < np; ++i) {
    const std::size_t e = pel[i];
    const auto n = element_nodes(e);
    for (int a = 0; a < 8; ++a)
      for (int c = 0; c < 3; ++c) {
        const Index r = map[3 * n[a] + c];
        if (r >= 0) trip.emplace_back(int(r), int(i), alpha_h2[e] * uh.div[3 * a + c]);
      }
  }
  Eigen::SparseMatrix<double> gm(static_cast<int>(nu), static_cast<int>(np));
  gm.setFromTriplets(trip.begin(), trip.end());
  return gm;
}

/// The kSparse pressure block A + G^T diag(w) G (lower triangle, compressed columns), from the element
/// stencils. Each entry is evaluated as Eigen's general sparse product and sum evaluate it (the sum
/// over the shared displacement dofs r in increasing order of G_ri (w_r G_rj), then A's entry added),
/// so the matrix and its factor are the same to the bit, in a fraction of the time.
Eigen::SparseMatrix<double> PoroelasticStepper::Impl::sparse_schur_matrix(const std::vector<double>& w,
                                                                          double dt) const {
  const auto& uh = unit_hex();
  // Rows of G (reduced displacement dof -> pressure dofs, increasing); a dof that two nodes of one
  // element share (ties) sums their entries in node order, as the triplet assembly does.
  std::vector<std::uint32_t> row_ptr(nu + 1, 0);
  for (std::size_t i = 0; i < np; ++i) {
    const auto n = element_nodes(pel[i]);
    for (int a = 0; a < 8; ++a)
      for (int c = 0; c < 3; ++c)
        if (const Index r = map[3 * n[a] + c]; r >= 0) ++row_ptr[std::size_t(r) + 1];
  }
  for (std::size_t r = 0; r < nu; ++r) row_ptr[r + 1] += row_ptr[r];
  std::vector<std::uint32_t> row_end(row_ptr.begin(), row_ptr.end() - 1), col(row_ptr[nu]);
  std::vector<double> val(row_ptr[nu]);
  std::vector<std::array<Index, 24>> dofs(np);  // per pressure dof: its element's reduced dofs, increasing
  std::vector<std::uint8_t> ndofs(np, 0);
  for (std::size_t i = 0; i < np; ++i) {
    const std::size_t e = pel[i];
    const auto n = element_nodes(e);
    auto& d = dofs[i];
    int m = 0;
    for (int a = 0; a < 8; ++a)
      for (int c = 0; c < 3; ++c) {
        const Index r = map[3 * n[a] + c];
        if (r < 0) continue;
        const double v = alpha_h2[e] * uh.div[3 * a + c];
        std::uint32_t& k = row_end[std::size_t(r)];
        if (k > row_ptr[std::size_t(r)] && col[k - 1] == i) {
          val[k - 1] += v;
        } else {
          col[k] = std::uint32_t(i), val[k] = v, ++k;
          d[std::size_t(m++)] = r;
        }
      }
    std::sort(d.begin(), d.begin() + m);
    ndofs[i] = std::uint8_t(m);
  }
  Eigen::SparseMatrix<double> out(static_cast<Index>(np), static_cast<Index>(np));
  std::vector<int> outer(np + 1, 0), inner;
  std::vector<double> value;
  inner.reserve(14 * np);
  value.reserve(14 * np);
  std::vector<double> acc(np);
  std::vector<std::uint32_t> seen(np, std::uint32_t(-1)), rows;
  for (std::size_t j = 0; j < np; ++j) {
    rows.clear();
    for (int q = 0; q < ndofs[j]; ++q) {
      const std::size_t r = std::size_t(dofs[j][std::size_t(q)]);
      std::uint32_t kj = row_ptr[r];
      while (col[kj] != j) ++kj;
      const double y = w[r] * val[kj];  // (diag(w) G)_rj
      for (std::uint32_t k = kj; k < row_end[r]; ++k) {  // rows i >= j of the lower triangle
        const std::uint32_t i = col[k];
        if (seen[i] != j) {
          seen[i] = std::uint32_t(j), acc[i] = val[k] * y, rows.push_back(i);
        } else {
          acc[i] += val[k] * y;
        }
      }
    }
    // A's entries in this column: the diagonal and the faces to later pressure dofs.
    auto a_entry = [&](std::uint32_t i) -> std::pair<bool, double> {
      if (i == j) return {true, a_diag(j, dt) + 0.0};
      for (int f = 0; f < 6; ++f)
        if (nb[i][f] == Index(j)) return {true, -dt * t_flow[i][f]};
      return {false, 0.0};
    };
    const std::size_t in_product = rows.size();
    if (seen[j] != j) rows.push_back(std::uint32_t(j));
    for (int f = 0; f < 6; ++f)
      if (const Index i = nb[j][f]; i > Index(j) && seen[std::size_t(i)] != j) rows.push_back(std::uint32_t(i));
    std::sort(rows.begin(), rows.end());
    for (const std::uint32_t i : rows) {
      const bool product = seen[i] == j && in_product > 0;
      const auto [in_a, a] = a_entry(i);
      inner.push_back(int(i));
      value.push_back(in_a ? (product ? a + acc[i] : a + 0.0) : 0.0 + acc[i]);
    }
    outer[j + 1] = int(inner.size());
  }
  out.resizeNonZeros(Index(inner.size()));
  std::copy(outer.begin(), outer.end(), out.outerIndexPtr());
  std::copy(inner.begin(), inner.end(), out.innerIndexPtr());
  std::copy(value.begin(), value.end(), out.valuePtr());
  return out;
}

/// sparse_schur_matrix by Eigen's general sparse product and sum (the former assembly; tests).
Eigen::SparseMatrix<double> PoroelasticStepper::Impl::sparse_schur_reference(const std::vector<double>& w,
                                                                             double dt) const {
  const Eigen::SparseMatrix<double> gm = coupling_matrix();
  const Eigen::Map<const Eigen::VectorXd> wv(w.data(), Index(w.size()));
  const Eigen::SparseMatrix<double> dg = wv.asDiagonal() * gm;
  const Eigen::SparseMatrix<double> gtg(gm.transpose() * dg);
  const auto trip = a_triplets(dt, std::vector<double>(np, 0.0));
  Eigen::SparseMatrix<double> m(static_cast<int>(np), static_cast<int>(np));
  m.setFromTriplets(trip.begin(), trip.end());
  m += Eigen::SparseMatrix<double>(gtg.triangularView<Eigen::Lower>());
  m.makeCompressed();
  return m;
}

PoroelasticStepper::LowerTriangle PoroelasticStepper::sparse_schur_matrix(double dt, bool general_product) const {
  const Impl& m = *impl_;
  const std::vector<double> w = m.schur_weights(m.lam, m.opt.schur_scale);
  const Eigen::SparseMatrix<double> a = general_product ? m.sparse_schur_reference(w, dt) : m.sparse_schur_matrix(w, dt);
  LowerTriangle out;
  out.outer.assign(a.outerIndexPtr(), a.outerIndexPtr() + a.outerSize() + 1);
  out.inner.assign(a.innerIndexPtr(), a.innerIndexPtr() + a.nonZeros());
  out.value.assign(a.valuePtr(), a.valuePtr() + a.nonZeros());
  return out;
}

void PoroelasticStepper::Impl::precondition(const std::vector<double>& r, std::vector<double>& z) const {
  const PoroPreconditioner& P = *pc;
  z.assign(nu + np, 0.0);
  auto pressure = [&] {
    Eigen::Map<const Eigen::VectorXd> rp(r.data() + nu, Index(np));
    Eigen::Map<Eigen::VectorXd> zp(z.data() + nu, Index(np));
    if (P.pchol)
      zp = P.pchol->solve(rp);
    else
      zp = P.pic->solve(rp);
  };
  // The two blocks are independent. The pressure factor's triangular solves are sequential and the
  // multigrid cycle's coarse levels run on one thread, so with a second core the pressure block runs
  // on its own thread while the cycle is on those levels (same numbers either way; beside the whole
  // cycle it would slow the two-thread fine level by a quarter).
  const bool beside = np > 0 && P.mg && second_core_free();
  if (P.mg) {
    expand(r, work_u);  // r's pressure tail is ignored (expand reads the first nu entries only)
    if (beside)
      P.mg->apply_preconditioner(work_u, work_y, std::function<void()>(pressure));
    else
      P.mg->apply_preconditioner(work_u, work_y);
    restrict_add(work_y, z);
  } else {
#pragma omp parallel for schedule(static)
    for (Index i = 0; i < Index(nu); ++i) z[std::size_t(i)] = P.inv_kdiag[std::size_t(i)] * r[std::size_t(i)];
  }
  if (!beside && np > 0) pressure();
}

/// Preconditioned MINRES (Paige–Saunders recurrences in the preconditioned inner product).
core::SolveStatus PoroelasticStepper::Impl::minres(const std::vector<double>& b, std::vector<double>& x, double dt) {
  build_preconditioner(dt);
  const std::size_t n = nu + np;
  std::vector<double> zb;
  precondition(b, zb);
  const double bnorm = std::sqrt(std::max(0.0, dot(b, zb)));
  last_iter = 0;
  if (bnorm == 0.0) {
    x.assign(n, 0.0);
    last_res = 0.0;
    return core::SolveStatus::kConverged;
  }
  std::vector<double> ax, v(n), v_old(n, 0.0), z, w(n, 0.0), w_old(n, 0.0), w_new(n), az;
  apply(x, ax, dt);
  for (std::size_t i = 0; i < n; ++i) v[i] = b[i] - ax[i];
  precondition(v, z);
  double gamma = std::sqrt(std::max(0.0, dot(z, v)));
  double gamma_old = 1.0, eta = gamma;
  double s_old = 0.0, s = 0.0, c_old = 1.0, c = 1.0;
  last_res = eta / bnorm;
  if (last_res <= opt.relative_tolerance) return core::SolveStatus::kConverged;
  std::vector<double> v_new(n), z_new;
  for (int it = 1; it <= opt.max_iterations; ++it) {
#pragma omp parallel for schedule(static)
    for (Index i = 0; i < Index(n); ++i) z[std::size_t(i)] /= gamma;
    apply(z, az, dt);
    const double delta = dot(az, z);
    const double cv = delta / gamma, cvo = gamma / gamma_old;
#pragma omp parallel for schedule(static)
    for (Index i = 0; i < Index(n); ++i) {
      const std::size_t k = std::size_t(i);
      v_new[k] = az[k] - cv * v[k] - cvo * v_old[k];
    }
    precondition(v_new, z_new);
    const double gamma_new = std::sqrt(std::max(0.0, dot(z_new, v_new)));
    const double a0 = c * delta - c_old * s * gamma;
    const double a1 = std::sqrt(a0 * a0 + gamma_new * gamma_new);
    const double a2 = s * delta + c_old * c * gamma;
    const double a3 = s_old * gamma;
    c_old = c;
    s_old = s;
    c = a0 / a1;
    s = gamma_new / a1;
    const double ce = c * eta;
#pragma omp parallel for schedule(static)
    for (Index i = 0; i < Index(n); ++i) {
      const std::size_t k = std::size_t(i);
      w_new[k] = (z[k] - a3 * w_old[k] - a2 * w[k]) / a1;
      x[k] += ce * w_new[k];
    }
    eta = -s * eta;
    std::swap(w_old, w);
    std::swap(w, w_new);
    std::swap(v_old, v);
    std::swap(v, v_new);
    std::swap(z, z_new);
    gamma_old = gamma;
    gamma = gamma_new;
    last_iter = it;
    last_res = std::abs(eta) / bnorm;
    if (last_res <= opt.relative_tolerance) return core::SolveStatus::kConverged;
    if (!(gamma > 0.0)) break;
  }
  return last_res <= opt.relative_tolerance ? core::SolveStatus::kConverged : core::SolveStatus::kNotConverged;
}

PoroelasticStepper::PoroelasticStepper(const PoroelasticProblem& problem, const PoroelasticOptions& options,
                                       const std::vector<std::vector<std::size_t>>& ties)
    : impl_(std::make_unique<Impl>()) {
  core::throw_if_broken(options.validate(), "PoroelasticOptions");
  impl_->prob = problem;
  impl_->opt = options;
  impl_->setup(ties);
}

PoroelasticStepper::~PoroelasticStepper() = default;

core::SolveStatus PoroelasticStepper::step(double load_factor, double dt_s, const std::vector<double>* guess_u,
                                           const std::vector<double>* guess_p) {
  Impl& m = *impl_;
  if (!(dt_s > 0.0) || !std::isfinite(load_factor)) return core::SolveStatus::kInfeasible;
  const std::size_t n = m.nu + m.np;
  // Right-hand side: load and the previous state's fluid content.
  std::vector<double> b(n, 0.0), ffull(m.prob.solid.force_N);
  for (auto& f : ffull) f *= load_factor;
  m.restrict_add(ffull, b);
  std::vector<double> content(m.np);  // fluid content G^T u + S p of the current state
  m.gtu(m.u, content);
  for (std::size_t i = 0; i < m.np; ++i) content[i] += m.s_diag[i] * m.p[m.pel[i]];
  // BDF2 needs the state before the last one, so a stepper's first step is backward Euler (taking the
  // state before a ramp as rest instead gained nothing on the defect model's updates,
  // bench/evaluate/README.md). A step more than 1 + sqrt(2) times the one before is backward Euler
  // too: variable-step BDF2 is not zero-stable beyond that ratio.
  const bool bdf2 = m.opt.time_scheme == PoroTimeScheme::kBdf2 && m.dt_before > 0.0 &&
                    dt_s <= (1.0 + std::sqrt(2.0)) * m.dt_before;
  // Backward Euler: m + dt H p = m_old. Variable-step BDF2 (w = dt / dt_before):
  // (1 + 2w)/(1 + w) m - (1 + w) m_old + w^2/(1 + w) m_older + dt H p = 0, divided by its first coefficient.
  const double w = bdf2 ? dt_s / m.dt_before : 0.0;
  const double a0 = bdf2 ? (1.0 + 2.0 * w) / (1.0 + w) : 1.0;
  double dt_eff = dt_s / a0;
  // Step lengths chosen to share one matrix (PoroelasticSequence's BDF2 ramp) meet it to rounding:
  // snapped, so the factor and the preconditioner of the previous step serve this one.
  if (bdf2 && std::abs(dt_eff - m.dt_matrix) <= 1e-12 * dt_eff) dt_eff = m.dt_matrix;
  for (std::size_t i = 0; i < m.np; ++i)
    b[m.nu + i] = bdf2 ? -((1.0 + w) * content[i] - w * w / (1.0 + w) * m.content_before[i]) / a0 : -content[i];
  const double dt_step = dt_s;
  dt_s = dt_eff;  // the matrix below is backward Euler's at this step length
  std::vector<double> x(n, 0.0);
  core::SolveStatus status;
  if (m.use_direct()) {
    if (m.cached_dt != dt_s || !m.ldlt) m.factor_direct(dt_s);
    if (m.ldlt->info() != Eigen::Success) return core::SolveStatus::kInfeasible;
    Eigen::Map<const Eigen::VectorXd> bv(b.data(), Index(n));
    Eigen::VectorXd xv = m.ldlt->solve(bv);
    for (std::size_t i = 0; i < n; ++i) x[i] = xv[Index(i)];
    m.last_iter = 0;
    // Residual in the preconditioner-free 2-norm relative to the rhs, as a sanity figure.
    std::vector<double> ax;
    m.apply(x, ax, dt_s);
    double rr = 0.0, bb = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      rr += (b[i] - ax[i]) * (b[i] - ax[i]);
      bb += b[i] * b[i];
    }
    m.last_res = bb > 0.0 ? std::sqrt(rr / bb) : 0.0;
    status = std::isfinite(m.last_res) && m.last_res < 1e-6 ? core::SolveStatus::kConverged
                                                            : core::SolveStatus::kNotConverged;
  } else {
    const std::vector<double>& gu0 = guess_u ? *guess_u : m.u;
    const std::vector<double>& gp0 = guess_p ? *guess_p : m.p;
    for (std::size_t r = 0; r < m.nu; ++r) x[r] = gu0[std::size_t(m.red_list[std::size_t(m.red_ptr[r])])];
    for (std::size_t i = 0; i < m.np; ++i) x[m.nu + i] = gp0[m.pel[i]];
    status = m.minres(b, x, dt_s);
  }
  m.expand(x, m.u);
  std::fill(m.p.begin(), m.p.end(), 0.0);
  for (std::size_t i = 0; i < m.np; ++i) m.p[m.pel[i]] = x[m.nu + i];
  m.content_before = std::move(content);
  m.dt_before = dt_step;
  m.dt_matrix = dt_s;
  return status;
}

const std::vector<double>& PoroelasticStepper::displacement() const { return impl_->u; }
const std::vector<double>& PoroelasticStepper::pressure() const { return impl_->p; }
int PoroelasticStepper::last_iterations() const { return impl_->last_iter; }
double PoroelasticStepper::last_relative_residual() const { return impl_->last_res; }
std::size_t PoroelasticStepper::num_unknowns() const { return impl_->nu + impl_->np; }

void PoroelasticStepper::fill_fields(PoroelasticSolution& out) const {
  const Impl& m = *impl_;
  out.fluid_velocity_mm_per_s.assign(m.ne, 0.0f);
  out.pore_pressure_MPa.assign(m.ne, 0.0f);
  // Strain and von Mises at element centres: the elastic recovery of fields.hpp.
  ElementFields ef = element_fields(m.prob.solid, m.u, m.opt.strain);
  out.octahedral_shear_strain = std::move(ef.octahedral_shear_strain);
  out.von_mises_MPa = std::move(ef.von_mises_MPa);
  const double h = m.h;
  const bool seepage = m.opt.velocity == FluidVelocity::kSeepage;
#pragma omp parallel for schedule(static)
  for (Index ei = 0; ei < Index(m.ne); ++ei) {
    const std::size_t e = std::size_t(ei);
    if (!m.active[e]) continue;
    const Index i = m.pidx[e];
    if (i < 0) continue;
    const std::size_t iu = std::size_t(i);
    const double pe = m.p[e];
    out.pore_pressure_MPa[e] = float(pe);
    const double ke = m.prob.permeability_mm4_per_Ns[e];
    double qv[3] = {0.0, 0.0, 0.0};
    for (int f = 0; f < 6; ++f) {
      const int d = f / 2;
      const double sign = (f % 2) ? 1.0 : -1.0;  // flux in +d through this face = sign * outward flux
      double outward = 0.0;                      // outward flux density through the face [mm/s]
      const Index j = m.nb[iu][f];
      if (j >= 0) {
        outward = m.t_flow[iu][f] / (h * h) * (pe - m.p[m.pel[std::size_t(j)]]);
      } else if (m.drained_face[iu][f]) {
        outward = 2.0 * ke / h * pe;
      }
      qv[d] += 0.5 * sign * outward;
    }
    double speed = std::sqrt(qv[0] * qv[0] + qv[1] * qv[1] + qv[2] * qv[2]);
    if (seepage) {
      const double por = m.prob.porosity[e];
      speed = por > 0.0 ? speed / por : 0.0;
    }
    out.fluid_velocity_mm_per_s[e] = float(speed);
  }
}

core::Violation PoroelasticReuse::validate() const {
  if (!(rebuild_growth >= 0.0 && std::isfinite(rebuild_growth)))
    return core::broken("rebuild_growth", rebuild_growth, "must be >= 0");
  return {};
}

struct PoroelasticSequence::State {
  PoroelasticOptions opt;
  PoroelasticReuse reuse;
  std::shared_ptr<PoroPreconditioner> pc = std::make_shared<PoroPreconditioner>();
  core::Grid3 grid{};
  bool have_grid = false;
  // States after each step of the last problem and of the one before (displacement, pressure per
  // element); `last` alone (one entry) after set_warm_start.
  std::vector<std::pair<std::vector<double>, std::vector<double>>> last, before;
  int built_iterations = -1;  // MINRES iterations of the solve that built pc's numeric part
  PoroelasticSequenceStats stats;  // builds and analyses of preconditioners dropped so far
  void fresh_preconditioner() {
    stats.preconditioner_builds += pc->builds;
    stats.symbolic_analyses += pc->analyses;
    pc = std::make_shared<PoroPreconditioner>();
    built_iterations = -1;
  }
};

PoroelasticSequence::PoroelasticSequence(const PoroelasticOptions& options, const PoroelasticReuse& reuse)
    : s_(std::make_unique<State>()) {
  core::throw_if_broken(options.validate(), "PoroelasticOptions");
  core::throw_if_broken(reuse.validate(), "PoroelasticReuse");
  s_->opt = options;
  s_->reuse = reuse;
}

PoroelasticSequence::~PoroelasticSequence() = default;

PoroelasticSequenceStats PoroelasticSequence::stats() const {
  PoroelasticSequenceStats st = s_->stats;
  st.preconditioner_builds += s_->pc->builds;
  st.symbolic_analyses += s_->pc->analyses;
  return st;
}

void PoroelasticSequence::set_warm_start(const PoroelasticSolution& solution) {
  State& S = *s_;
  S.last.assign(1, {solution.displacement_mm, solution.pressure_MPa});
  S.before.clear();
  S.pc->invalidate();
  S.built_iterations = -1;
}

const char* to_string(PoroTimeScheme scheme) {
  return scheme == PoroTimeScheme::kBdf2 ? "bdf2" : "euler";
}

std::vector<double> ramp_step_ends(int steps, PoroTimeScheme scheme) {
  std::vector<double> h(std::size_t(std::max(steps, 0)), 1.0);
  if (scheme == PoroTimeScheme::kBdf2) {
    // Step k > 1 (ratio w = h_k / h_{k-1}) has the matrix of a backward-Euler step of length
    // h_k (1 + w) / (1 + 2 w); each is chosen to make that h_1: w^2 + (1 - 2 r) w - r = 0 with
    // r = h_1 / h_{k-1}. The ratios are at most the golden ratio (step 2), inside variable-step
    // BDF2's zero-stability bound 1 + sqrt(2), and tend to 1 with h_k -> 1.5 h_1.
    for (std::size_t k = 1; k < h.size(); ++k) {
      const double r = h[0] / h[k - 1];
      const double w = 0.5 * ((2.0 * r - 1.0) + std::sqrt((1.0 - 2.0 * r) * (1.0 - 2.0 * r) + 4.0 * r));
      h[k] = w * h[k - 1];
    }
  }
  std::vector<double> ends(h.size() + 1, 0.0);
  for (std::size_t k = 0; k < h.size(); ++k) ends[k + 1] = ends[k] + h[k];
  const double total = ends.back();
  for (auto& e : ends) e /= total;
  ends.back() = 1.0;
  return ends;
}

PoroelasticSolution PoroelasticSequence::solve(const PoroelasticProblem& problem) {
  State& S = *s_;
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  PoroelasticSolution sol;
  ++S.stats.solves;
  if (!(problem.ramp_time_s > 0.0) || problem.time_steps < 1) {
    sol.status = core::SolveStatus::kInfeasible;
    return sol;
  }
  const core::Grid3& g = problem.solid.grid;
  const std::size_t ne = g.size(), nn = num_nodes(g);
  if (S.have_grid && (g.nx != S.grid.nx || g.ny != S.grid.ny || g.nz != S.grid.nz || g.h != S.grid.h)) {
    S.last.clear();
    S.before.clear();
    S.fresh_preconditioner();
  }
  S.grid = g;
  S.have_grid = true;
  std::unique_ptr<PoroelasticStepper> stepper;
  try {
    stepper = std::make_unique<PoroelasticStepper>(problem, S.opt);
  } catch (const core::InputError&) {
    sol.status = core::SolveStatus::kInfeasible;
    sol.wall_s = elapsed();
    return sol;
  }
  if (!S.reuse.symbolic) S.fresh_preconditioner();
  const bool reuse_numeric = S.reuse.numeric && S.built_iterations >= 0 && S.pc->dt > 0.0;
  if (!reuse_numeric) S.pc->invalidate();
  stepper->impl_->pc = S.pc;

  auto sized = [&](const std::pair<std::vector<double>, std::vector<double>>& st) {
    return st.first.size() == 3 * nn && st.second.size() == ne;
  };
  const int steps = problem.time_steps;
  const bool have_last = !S.last.empty() && sized(S.last.back());
  const bool same_step = have_last && int(S.last.size()) == steps && sized(S.last.front());
  const bool two = same_step && int(S.before.size()) == steps && sized(S.before.front()) && sized(S.before.back());
  // Backward Euler's equal steps are computed as before the graded ones existed (the same bits).
  const bool equal = S.opt.time_scheme == PoroTimeScheme::kBackwardEuler;
  const std::vector<double> ends = equal ? std::vector<double>{} : ramp_step_ends(steps, S.opt.time_scheme);
  sol.status = core::SolveStatus::kConverged;
  std::vector<std::pair<std::vector<double>, std::vector<double>>> states;
  std::vector<double> gu, gp;
  for (int s = 1; s <= steps; ++s) {
    const double frac = equal ? double(s) / steps : ends[std::size_t(s)];
    const double dt = equal ? problem.ramp_time_s / steps
                            : problem.ramp_time_s * (ends[std::size_t(s)] - ends[std::size_t(s - 1)]);
    const std::vector<double>* pu = nullptr;
    const std::vector<double>* pp = nullptr;
    auto scaled = [&](const std::vector<double>& u, const std::vector<double>& p, double c) {
      gu = u;
      gp = p;
      for (auto& v : gu) v *= c;
      for (auto& v : gp) v *= c;
      pu = &gu;
      pp = &gp;
    };
    const auto& step_last = same_step ? S.last[std::size_t(s - 1)] : S.last.back();
    if (S.reuse.guess == PoroGuess::kExtrapolated && two) {
      const auto& a = S.last[std::size_t(s - 1)];
      const auto& b = S.before[std::size_t(s - 1)];
      gu.resize(a.first.size());
      gp.resize(a.second.size());
      for (std::size_t i = 0; i < gu.size(); ++i) gu[i] = 2.0 * a.first[i] - b.first[i];
      for (std::size_t i = 0; i < gp.size(); ++i) gp[i] = 2.0 * a.second[i] - b.second[i];
      pu = &gu;
      pp = &gp;
    } else if (S.reuse.guess != PoroGuess::kScaledLast && same_step) {
      pu = &step_last.first;
      pp = &step_last.second;
    } else if (have_last) {
      scaled(S.last.back().first, S.last.back().second, frac);
    } else if (s > 1) {
      // Linear extrapolation in the load: the state at step s-1 scaled by the ratio of the loads.
      scaled(stepper->displacement(), stepper->pressure(),
             equal ? double(s) / double(s - 1) : frac / ends[std::size_t(s - 1)]);
    }
    const auto st = stepper->step(frac, dt, pu, pp);
    sol.iterations += stepper->last_iterations();
    sol.relative_residual = std::max(sol.relative_residual, stepper->last_relative_residual());
    if (st != core::SolveStatus::kConverged) sol.status = st;
    if (st == core::SolveStatus::kInfeasible) break;
    states.emplace_back(stepper->displacement(), stepper->pressure());
  }
  sol.displacement_mm = stepper->displacement();
  sol.pressure_MPa = stepper->pressure();
  stepper->fill_fields(sol);
  if (sol.status == core::SolveStatus::kConverged && int(states.size()) == steps) {
    S.before = std::move(S.last);
    S.last = std::move(states);
  } else {
    S.last.clear();
    S.before.clear();
  }
  // Numeric reuse: a preconditioner built in this solve is judged against this solve's iterations;
  // a reused one that needed clearly more is rebuilt for the next problem.
  if (!reuse_numeric) {
    S.built_iterations = sol.iterations;
  } else if (double(sol.iterations) > (1.0 + S.reuse.rebuild_growth) * double(S.built_iterations)) {
    S.pc->invalidate();
    S.built_iterations = -1;
  }
  if (sol.status != core::SolveStatus::kConverged) {
    S.pc->invalidate();
    S.built_iterations = -1;
  }
  sol.wall_s = elapsed();
  return sol;
}

PoroelasticSolution solve_poroelastic(const PoroelasticProblem& problem, const PoroelasticOptions& options,
                                      const PoroelasticSolution* warm_start) {
  core::throw_if_broken(options.validate(), "PoroelasticOptions");
  PoroelasticSequence seq(options);
  if (warm_start) seq.set_warm_start(*warm_start);
  return seq.solve(problem);
}

}  // namespace fgs::fem
