// Coarse-space study on the real plated-defect model, with assembled matrices (a diagnostic, not the
// production solver): PCG with a multigrid V-cycle built like the solver's (trilinear prolongation onto
// coarse node copies, one copy per connected piece of each hat support, Galerkin coarse operators,
// Chebyshev(Jacobi) degree 2, CHOLMOD on the coarsest level), where the pieces may in addition be split
// by stiffness class: a node is "stiff" if it touches an element with E >= split * max E, and within a
// hat support only nodes of one class are joined. The split coarse space contains the unsplit one (each
// unsplit basis function is the sum of its split pieces), so it can only help a two-level method; the
// question is how much, and at what growth of the coarse operators.
//
// Usage: coarse_space_study [--design designs/radial_type1.toml] [--h 1.0] [--split 0,0.9,1e-3]
//        [--coarse 3000] [--levels 16]
// One JSON object per line: per level dofs and nonzeros, then iterations and times.
#include <omp.h>

#include <Eigen/CholmodSupport>
#include <Eigen/Sparse>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numeric>
#include <string>
#include <vector>

#include "bench/fem/parse_list.hpp"
#include "core/error.hpp"
#include "defect/fe_problem.hpp"
#include "evaluate/scaffold_case.hpp"
#include "evaluate/stress_analysis.hpp"
#include "fem/hex8.hpp"
#include "io/defect_io.hpp"
#include "io/design_io.hpp"

namespace {

using SpMat = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;
using Vec = Eigen::VectorXd;

struct Level {
  int nx = 0, ny = 0, nz = 0;      // cells of this level's grid
  std::vector<int> pos;            // grid node per node
  std::vector<std::uint8_t> cls;   // stiffness class per node
  SpMat A;                         // 3 dofs per node; fixed / empty dofs are identity rows
  Vec inv_diag;
  std::vector<std::uint8_t> free;  // per dof
  double lmax = 1.0;
  SpMat P, R;                      // prolongation from the next coarser level, and its transpose
  mutable Vec x, b, r;
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void finish_level(Level& L) {
  const Eigen::Index n = L.A.rows();
  L.inv_diag.resize(n);
  L.free.assign(std::size_t(n), 0);
  double dmax = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) dmax = std::max(dmax, L.A.coeff(i, i));
  for (Eigen::Index i = 0; i < n; ++i) {
    const double d = L.A.coeff(i, i);
    if (d > 1e-14 * dmax) {
      L.inv_diag[i] = 1.0 / d, L.free[std::size_t(i)] = 1;
    } else {
      L.inv_diag[i] = 0.0;
    }
  }
  // Empty dofs: zero their rows and columns (tiny round-off) and put 1 on the diagonal.
  SpMat B(n, n);
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(std::size_t(L.A.nonZeros()));
  for (Eigen::Index i = 0; i < n; ++i)
    for (SpMat::InnerIterator it(L.A, i); it; ++it)
      if (L.free[std::size_t(i)] && L.free[std::size_t(it.col())]) t.emplace_back(int(i), int(it.col()), it.value());
  for (Eigen::Index i = 0; i < n; ++i)
    if (!L.free[std::size_t(i)]) t.emplace_back(int(i), int(i), 1.0);
  B.setFromTriplets(t.begin(), t.end());
  L.A = std::move(B);
  // lmax(D^-1 A) by power iteration (the free dofs only).
  Vec v(n);
  for (Eigen::Index i = 0; i < n; ++i) v[i] = L.free[std::size_t(i)] ? std::sin(0.37 * double(i) + 1.0) : 0.0;
  double lam = 1.0;
  for (int it = 0; it < 30; ++it) {
    Vec w = L.inv_diag.cwiseProduct(L.A * v);
    lam = v.dot(w) / v.dot(v);
    v = w / w.norm();
  }
  L.lmax = lam;
  L.x.resize(n), L.b.resize(n), L.r.resize(n);
}

// Fine level: grid nodes touching an active element; Ke = h (lambda K_lambda + mu K_mu).
Level fine_level(const fgs::fem::ElasticProblem& pb, double split, std::vector<int>& node_of_grid) {
  using namespace fgs;
  Level L;
  L.nx = pb.grid.nx, L.ny = pb.grid.ny, L.nz = pb.grid.nz;
  const std::size_t nn = fem::num_nodes(pb.grid);
  node_of_grid.assign(nn, -1);
  float emax = 0.0f;
  for (float e : pb.youngs_MPa) emax = std::max(emax, e);
  const float thr = split > 0.0 ? float(split) * emax : 2.0f * emax + 1.0f;
  std::vector<std::uint8_t> stiff(nn, 0);
  // body(element, its 8 grid nodes) over the active elements.
  auto for_active = [&](auto&& body) {
    std::size_t nodes[8];
    for (int k = 0; k < L.nz; ++k)
      for (int j = 0; j < L.ny; ++j)
        for (int i = 0; i < L.nx; ++i) {
          const std::size_t e = std::size_t(i) + std::size_t(L.nx) * (std::size_t(j) + std::size_t(L.ny) * std::size_t(k));
          if (!(pb.youngs_MPa[e] > 0.0f)) continue;
          for (int a = 0; a < 8; ++a) {
            const auto c = fem::hex8::corner(a);
            nodes[a] = fem::node_index(pb.grid, i + c[0], j + c[1], k + c[2]);
          }
          body(e, nodes);
        }
  };
  for_active([&](std::size_t e, const std::size_t* nodes) {
    for (int a = 0; a < 8; ++a) {
      if (node_of_grid[nodes[a]] < 0) node_of_grid[nodes[a]] = 0;
      if (pb.youngs_MPa[e] >= thr) stiff[nodes[a]] = 1;
    }
  });
  int count = 0;
  for (std::size_t g = 0; g < nn; ++g)
    if (node_of_grid[g] >= 0) {
      node_of_grid[g] = count++;
      L.pos.push_back(int(g));
      L.cls.push_back(stiff[g]);
    }
  std::vector<Eigen::Triplet<double>> t;
  const auto& kl = fem::hex8::unit_lambda_stiffness();
  const auto& km = fem::hex8::unit_mu_stiffness();
  for_active([&](std::size_t e, const std::size_t* nodes) {
    const double hl = pb.grid.h * fem::hex8::lame_lambda(pb.youngs_MPa[e], pb.poisson[e]);
    const double hm = pb.grid.h * fem::hex8::lame_mu(pb.youngs_MPa[e], pb.poisson[e]);
    int id[24];
    for (int a = 0; a < 8; ++a)
      for (int c = 0; c < 3; ++c)
        id[3 * a + c] = ((pb.fixed[nodes[a]] >> c) & 1) ? -1 : 3 * node_of_grid[nodes[a]] + c;
    for (int r = 0; r < 24; ++r)
      for (int c = 0; c < 24; ++c)
        if (id[r] >= 0 && id[c] >= 0) t.emplace_back(id[r], id[c], hl * kl(r, c) + hm * km(r, c));
  });
  L.A.resize(3 * count, 3 * count);
  L.A.setFromTriplets(t.begin(), t.end());
  finish_level(L);
  return L;
}

struct Dsu {
  std::vector<int> parent;
  int find(int n) {
    while (parent[std::size_t(n)] != n) n = parent[std::size_t(n)] = parent[std::size_t(parent[std::size_t(n)])];
    return n;
  }
};

// Coarse level of F: per coarse grid node, the nodes of F strictly inside its hat (offsets in {-1,0,1})
// joined through the block graph of A when of one class; one copy per piece; trilinear weights.
// Prolongation improvement (after the trilinear one): smooth > 0: P <- (I - smooth/lmax D^-1 A) P, the
// smoothed-aggregation step (wider coarse stencils); emin_steps > 0: the same step restricted to P's
// sparsity pattern, with each row's update shifted so that its weights still sum to the identity per
// component (translations kept), repeated emin_steps times: an energy-minimising prolongation that keeps
// the trilinear supports (so the coarse operator keeps its 27-point element structure).
double g_smooth = 0.0;
int g_emin_steps = 0;
double g_emin_omega = 0.6;

void improve_prolongation(const Level& F, SpMat& P) {
  if (g_smooth > 0.0) {
    SpMat DA = F.inv_diag.asDiagonal() * F.A;
    SpMat S = DA * P;
    P = (P - (g_smooth / F.lmax) * S).pruned();
  }
  for (int step = 0; step < g_emin_steps; ++step) {
    SpMat DA = F.inv_diag.asDiagonal() * F.A;
    SpMat S = DA * P;
    // Restrict the update to P's pattern; per row and component, subtract the mean of the update over
    // the row's coarse nodes (so the sum over coarse nodes of each component's weight is unchanged).
    const Eigen::Index n = P.rows();
    for (Eigen::Index i = 0; i < n; ++i) {
      // update restricted to pattern
      std::vector<std::pair<int, double>> upd;
      for (SpMat::InnerIterator it(P, i); it; ++it) upd.emplace_back(int(it.col()), S.coeff(i, it.col()));
      // mean per column component (the weights from component cc of coarse nodes into component comp)
      double mean[3] = {0, 0, 0};
      int cntc[3] = {0, 0, 0};
      for (auto& u : upd) mean[u.first % 3] += u.second, ++cntc[u.first % 3];
      for (int cc = 0; cc < 3; ++cc) if (cntc[cc]) mean[cc] /= cntc[cc];
      std::size_t q = 0;
      for (SpMat::InnerIterator it(P, i); it; ++it, ++q)
        it.valueRef() -= (g_emin_omega / F.lmax) * (upd[q].second - mean[upd[q].first % 3]);
    }
  }
}

Level coarsen(Level& F) {
  Level C;
  C.nx = (F.nx + 1) / 2, C.ny = (F.ny + 1) / 2, C.nz = (F.nz + 1) / 2;
  const int fx1 = F.nx + 1, fy1 = F.ny + 1;
  const int nfn = int(F.pos.size());
  // Fine nodes by grid node.
  std::vector<int> at(std::size_t(fx1) * std::size_t(fy1) * std::size_t(F.nz + 1), -1);
  // Several nodes (copies) may share a grid node: chain them.
  std::vector<int> next(std::size_t(nfn), -1);
  for (int n = 0; n < nfn; ++n) next[std::size_t(n)] = at[std::size_t(F.pos[std::size_t(n)])], at[std::size_t(F.pos[std::size_t(n)])] = n;
  // Block adjacency of A.
  std::vector<std::vector<int>> adj(static_cast<std::size_t>(nfn));
  for (int n = 0; n < nfn; ++n) {
    for (int c = 0; c < 3; ++c)
      for (SpMat::InnerIterator it(F.A, 3 * n + c); it; ++it) {
        const int m = int(it.col()) / 3;
        if (m != n && it.value() != 0.0) adj[std::size_t(n)].push_back(m);
      }
    auto& a = adj[std::size_t(n)];
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
  }
  Dsu d;
  d.parent.assign(std::size_t(nfn), 0);
  std::vector<int> stamp(std::size_t(nfn), -1), copy_of(std::size_t(nfn), -1), rstamp(std::size_t(nfn), -1);
  std::vector<Eigen::Triplet<double>> pt;
  std::vector<int> inside;
  int s = 0, ncopies = 0;
  for (int K = 0; K <= C.nz; ++K)
    for (int J = 0; J <= C.ny; ++J)
      for (int I = 0; I <= C.nx; ++I, ++s) {
        inside.clear();
        for (int k = 2 * K - 1; k <= 2 * K + 1; ++k)
          for (int j = 2 * J - 1; j <= 2 * J + 1; ++j)
            for (int i = 2 * I - 1; i <= 2 * I + 1; ++i) {
              if (i < 0 || j < 0 || k < 0 || i > F.nx || j > F.ny || k > F.nz) continue;
              for (int n = at[std::size_t(i + fx1 * (j + fy1 * k))]; n >= 0; n = next[std::size_t(n)]) {
                inside.push_back(n);
                stamp[std::size_t(n)] = s;
                d.parent[std::size_t(n)] = n;
              }
            }
        for (int n : inside)
          for (int m : adj[std::size_t(n)])
            if (stamp[std::size_t(m)] == s && F.cls[std::size_t(m)] == F.cls[std::size_t(n)]) {
              const int a = d.find(n), b = d.find(m);
              if (a != b) d.parent[std::size_t(b)] = a;
            }
        const int grid_node = I + (C.nx + 1) * (J + (C.ny + 1) * K);
        for (int n : inside) {
          const int r = d.find(n);
          if (rstamp[std::size_t(r)] != s) {
            rstamp[std::size_t(r)] = s, copy_of[std::size_t(r)] = ncopies++;
            C.pos.push_back(grid_node);
            C.cls.push_back(F.cls[std::size_t(n)]);
          }
          const int g = F.pos[std::size_t(n)];
          const int di = g % fx1 - 2 * I, dj = (g / fx1) % fy1 - 2 * J, dk = g / (fx1 * fy1) - 2 * K;
          const double w = (di ? 0.5 : 1.0) * (dj ? 0.5 : 1.0) * (dk ? 0.5 : 1.0);
          for (int c = 0; c < 3; ++c)
            if (F.free[std::size_t(3 * n + c)]) pt.emplace_back(3 * n + c, 3 * copy_of[std::size_t(r)] + c, w);
        }
      }
  F.P.resize(3 * nfn, 3 * ncopies);
  F.P.setFromTriplets(pt.begin(), pt.end());
  if (g_emin_steps > 0) {  // make the pattern 3x3 blocks, so that cross-component weights can appear
    std::vector<Eigen::Triplet<double>> full;
    for (Eigen::Index i = 0; i < F.P.rows(); ++i)
      for (SpMat::InnerIterator it(F.P, i); it; ++it)
        for (int c = 0; c < 3; ++c) {
          const int col = int(it.col() / 3) * 3 + c;
          full.emplace_back(int(i), col, col == it.col() ? it.value() : 0.0);
        }
    F.P.setFromTriplets(full.begin(), full.end());
  }
  improve_prolongation(F, F.P);
  F.R = F.P.transpose();
  SpMat AP = F.A * F.P;
  C.A = (F.R * AP).pruned();
  finish_level(C);
  return C;
}

void chebyshev(const Level& L, bool zero_init) {
  const double hi = 1.1 * L.lmax, lo = L.lmax / 20.0;
  const double theta = 0.5 * (hi + lo), delta = 0.5 * (hi - lo), sigma = theta / delta;
  double rho = 1.0 / sigma;
  Vec dvec;
  if (zero_init) {
    dvec = L.inv_diag.cwiseProduct(L.b) / theta;
    L.x = dvec;
  } else {
    L.r = L.b - L.A * L.x;
    dvec = L.inv_diag.cwiseProduct(L.r) / theta;
    L.x += dvec;
  }
  // Second step (degree 2, as the solver's default).
  const double rho_new = 1.0 / (2.0 * sigma - rho);
  L.r = L.b - L.A * L.x;
  dvec = rho_new * rho * dvec + (2.0 * rho_new / delta) * L.inv_diag.cwiseProduct(L.r);
  L.x += dvec;
}

struct Hierarchy {
  std::vector<Level> lv;
  Eigen::CholmodDecomposition<Eigen::SparseMatrix<double>, Eigen::Lower> coarse;
  void cycle(std::size_t l) const {
    const Level& L = lv[l];
    if (l + 1 == lv.size()) {
      L.x = const_cast<Hierarchy*>(this)->coarse.solve(L.b);
      for (Eigen::Index i = 0; i < L.x.size(); ++i)
        if (!L.free[std::size_t(i)]) L.x[i] = 0.0;
      return;
    }
    chebyshev(L, true);
    L.r = L.b - L.A * L.x;
    const Level& C = lv[l + 1];
    C.b = L.R * L.r;
    for (Eigen::Index i = 0; i < C.b.size(); ++i)
      if (!C.free[std::size_t(i)]) C.b[i] = 0.0;
    cycle(l + 1);
    L.x += L.P * C.x;
    chebyshev(L, false);
  }
};

}  // namespace

int main(int argc, char** argv) {
  using namespace fgs;
  std::string design_path = "designs/radial_type1.toml", defect_path = "designs/defects/ovine_femur_30mm.toml";
  double h = 1.0;
  std::vector<double> splits{0.0, 0.9, 1e-3};
  int coarse_max = 3000, max_levels = 16;
  for (int i = 1; i < argc; ++i) {
    const bool has = i + 1 < argc;
    if (!std::strcmp(argv[i], "--design") && has) design_path = argv[++i];
    else if (!std::strcmp(argv[i], "--h") && has) h = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--split") && has) splits = bench::parse_list(argv[++i]);
    else if (!std::strcmp(argv[i], "--coarse") && has) coarse_max = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--levels") && has) max_levels = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--smooth") && has) g_smooth = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--emin") && has) g_emin_steps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--emin-omega") && has) g_emin_omega = std::atof(argv[++i]);
    else {
      std::fprintf(stderr, "unknown or incomplete option %s\n", argv[i]);
      return 2;
    }
  }
  try {
    const geometry::Design design = io::load_design(design_path);
    const defect::DefectSpec spec = io::load_defect(defect_path);
    const evaluate::ScaffoldCase c = evaluate::build_case(design, spec);
    const int k = int(std::lround(h / spec.mesh.lattice_mm));
    const auto props = evaluate::day0_properties(c.model, k);
    const fem::ElasticProblem pb = defect::make_elastic_problem(c.model, k, props);
    for (double split : splits) {
      const auto t0 = std::chrono::steady_clock::now();
      Hierarchy H;
      std::vector<int> node_of_grid;
      H.lv.push_back(fine_level(pb, split, node_of_grid));
      while (H.lv.back().A.rows() > coarse_max && int(H.lv.size()) < max_levels) {
        Level C = coarsen(H.lv.back());
        const bool stalled = 4 * C.A.rows() > 3 * H.lv.back().A.rows();
        H.lv.push_back(std::move(C));
        if (stalled) break;
      }
      for (std::size_t l = 0; l < H.lv.size(); ++l) {
        std::size_t stiff = 0;
        for (auto v : H.lv[l].cls) stiff += v;
        std::printf("{\"split\":%g,\"level\":%zu,\"dofs\":%ld,\"nonzeros\":%ld,\"stiff_nodes\":%zu,\"lmax\":%.3f}\n", split, l,
                    long(H.lv[l].A.rows()), long(H.lv[l].A.nonZeros()), stiff, H.lv[l].lmax);
      }
      Eigen::SparseMatrix<double> Ac = H.lv.back().A;
      for (Eigen::Index i = 0; i < Ac.rows(); ++i) Ac.coeffRef(i, i) *= 1.0 + 1e-10;  // as the solver's shift
      H.coarse.compute(Ac);
      if (H.coarse.info() != Eigen::Success) std::printf("{\"split\":%g,\"coarsest_factor\":\"failed\"}\n", split);
      const double setup = seconds_since(t0);
      // PCG on the fine level, right-hand side = the model's forces.
      const Level& F = H.lv[0];
      Vec b = Vec::Zero(F.A.rows());
      for (std::size_t g = 0; g < node_of_grid.size(); ++g)
        if (node_of_grid[g] >= 0)
          for (int cc = 0; cc < 3; ++cc)
            if (F.free[std::size_t(3 * node_of_grid[g] + cc)]) b[3 * node_of_grid[g] + cc] = pb.force_N[3 * g + std::size_t(cc)];
      const auto t1 = std::chrono::steady_clock::now();
      Vec x = Vec::Zero(b.size()), r = b, z, p, q;
      auto prec = [&](const Vec& in, Vec& out) {
        F.b = in;
        H.cycle(0);
        out = F.x;
      };
      prec(r, z);
      p = z;
      double rz = r.dot(z);
      const double bn = b.norm();
      int it = 0;
      for (; it < 1000 && r.norm() > 1e-8 * bn; ++it) {
        q = F.A * p;
        const double a = rz / p.dot(q);
        x += a * p, r -= a * q;
        prec(r, z);
        const double rz2 = r.dot(z);
        p = z + (rz2 / rz) * p;
        rz = rz2;
      }
      std::printf("{\"split\":%g,\"element_mm\":%g,\"levels\":%zu,\"iterations\":%d,\"true_residual\":%.3e,\"setup_s\":%.2f,\"solve_s\":%.2f}\n",
                  split, h, H.lv.size(), it, (b - F.A * x).norm() / bn, setup, seconds_since(t1));
      std::fflush(stdout);
    }
  } catch (const core::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  return 0;
}
