#include "fem/elastic_solver.hpp"

#include <omp.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Sparse>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <unordered_map>
#include <thread>
#include <tuple>
#include <utility>

#include "core/blas_threads.hpp"
#include "fem/cholmod_analysis.hpp"
#include "fem/hex8.hpp"
#include "fem/target_clones.hpp"

namespace fgs::fem {
namespace {

using hex8::Matrix24;
using hex8::Vector24;
using Vec = std::vector<double>;

int resolve_threads(int threads) { return threads > 0 ? threads : std::max(1, omp_get_max_threads()); }

// Threads for a loop over n entries: small loops run serially (a parallel region costs more than it saves).
int threads_for(std::size_t n, int nt) { return n < 50000 ? 1 : nt; }

// Coarse levels from this size share the cores with the cycle's products when no side work runs
// (ElasticSolver::Impl::product_threads).
constexpr std::size_t kSharedCoarseDofs = 10000;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// ---------------------------------------------------------------------------------------------------
// Deterministic vector kernels: fixed chunks, partial sums added in chunk order.
constexpr std::size_t kChunk = 8192;

// sum_i term(i) over [0, n) in fixed chunks, partial sums added in chunk order (term may also update
// vectors at i: each i is visited once).
template <class Term>
double chunked_sum(std::size_t n, int nt, Term&& term) {
  nt = threads_for(n, nt);
  const std::size_t nchunks = (n + kChunk - 1) / kChunk;
  std::vector<double> part(nchunks, 0.0);
#pragma omp parallel for schedule(static) num_threads(nt)
  for (std::ptrdiff_t c = 0; c < std::ptrdiff_t(nchunks); ++c) {
    const std::size_t lo = std::size_t(c) * kChunk, hi = std::min(n, lo + kChunk);
    double s = 0.0;
    for (std::size_t i = lo; i < hi; ++i) s += term(i);
    part[std::size_t(c)] = s;
  }
  double s = 0.0;
  for (double p : part) s += p;
  return s;
}

double dot(const Vec& a, const Vec& b, int nt) {
  return chunked_sum(a.size(), nt, [&](std::size_t i) { return a[i] * b[i]; });
}

// x += alpha p, r -= alpha q, returning |r|^2 in one pass (chunked like dot(), so the same value).
double cg_update(double alpha, const Vec& p, const Vec& q, Vec& x, Vec& r, int nt) {
  return chunked_sum(r.size(), nt, [&](std::size_t i) {
    x[i] = alpha * p[i] + x[i];
    r[i] = -alpha * q[i] + r[i];
    return r[i] * r[i];
  });
}

// y = a*x + b*y
void axpby(double a, const Vec& x, double b, Vec& y, int nt) {
  nt = threads_for(x.size(), nt);
#pragma omp parallel for schedule(static) num_threads(nt)
  for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(x.size()); ++i) y[i] = a * x[i] + b * y[i];
}

// ---------------------------------------------------------------------------------------------------
// Trilinear prolongation weights inside one coarse cell: W_c(a, A) for child c (fine element at offset
// c in {0,1}^3 inside the coarse element), fine local node a, coarse local node A. As G_c = W_c (x) I3.
Matrix24 child_prolongation(int child) {
  const auto c = hex8::corner(child);
  Matrix24 g = Matrix24::Zero();
  for (int a = 0; a < 8; ++a) {
    const auto ca = hex8::corner(a);
    for (int A = 0; A < 8; ++A) {
      const auto cA = hex8::corner(A);
      double w = 1.0;
      for (int d = 0; d < 3; ++d) {
        const int p = c[d] + ca[d];  // fine position 0, 1, 2 inside the coarse cell
        w *= p == 1 ? 0.5 : ((p == 0) == (cA[d] == 0) ? 1.0 : 0.0);
      }
      if (w != 0.0)
        for (int d = 0; d < 3; ++d) g(3 * a + d, 3 * A + d) = w;
    }
  }
  return g;
}

struct ChildTables {
  std::array<Matrix24, 8> g, lam, mu;  // G_c and G_c^T K_unit G_c
  ChildTables() {
    for (int c = 0; c < 8; ++c) {
      g[c] = child_prolongation(c);
      lam[c] = g[c].transpose() * hex8::unit_lambda_stiffness() * g[c];
      mu[c] = g[c].transpose() * hex8::unit_mu_stiffness() * g[c];
    }
  }
};
const ChildTables& child_tables() {
  static const ChildTables t;
  return t;
}

// ---------------------------------------------------------------------------------------------------
// One level of the hierarchy. Level 0 is the fine grid, matrix-free (h*lambda, h*mu per active element,
// nodes = grid nodes). A coarse level lives on the grid coarsened by 2 (rounded up), but its nodes are
// copies of grid nodes: a coarse grid node gets one copy per connected piece of the fine nodes in the
// support of its hat function, joined through the active fine elements there and only within one
// stiffness class (cls), so parts separated by a thin void (a plate beside a bone) are not glued
// together by the coarse space, and neither are the stiffest bodies and the tissue on them. Each coarse
// element (a coarse cell and the copies its children interpolate from, 8 or up to kMaxNodes, by corner)
// stores its Galerkin matrix whole, in single precision, by columns. Vectors have 3 entries per
// node and are 0 on non-free dofs.
constexpr int kMaxNodes = 16;  // nodes of a coarse element: two stiffness classes per corner at most
// An element matrix of any level, on the stack (3 x up to kMaxNodes square).
using ElementMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3 * kMaxNodes, 3 * kMaxNodes>;
using ElementVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3 * kMaxNodes, 1>;

struct Level {
  int nx = 0, ny = 0, nz = 0;                  // cells
  std::size_t nx1 = 0, ny1 = 0, nz1 = 0;        // grid nodes per direction
  std::size_t nnodes = 0, ndof = 0;             // nodes (copies) and 3 * nodes
  std::vector<std::uint32_t> node_pos;          // grid node flat index per node
  std::vector<std::uint32_t> elems;             // cell flat index per element, non-decreasing
  std::vector<std::uint32_t> base;              // level 0: node of local node 0, per element
  std::vector<std::uint32_t> enodes;            // coarse: nodes per element, by corner (hex8 order)
  std::vector<std::uint32_t> eptr;              // coarse: element p's nodes are enodes[eptr[p], eptr[p+1])
  std::vector<std::size_t> kptr;                // coarse: element p's matrix starts at ke[kptr[p]] (shared)
  std::vector<std::uint8_t> cls;                // per node: stiffness class (1 = stiff)
  std::vector<std::size_t> slab;                // element offsets per cell layer k (nz + 1)
  bool matrix_free = false;
  std::vector<double> hlam, hmu;                // level 0: h*lambda, h*mu per element
  std::vector<float> ke;                        // coarse: element matrices by columns (float), each distinct one once
  std::vector<std::uint8_t> free;               // per dof
  std::vector<double> inv_diag;                 // per dof (0 on non-free)
  std::size_t free_count = 0;
  double lmax = 1.0;                            // estimate of lambda_max(D^-1 A)
  // Prolongation from the next coarser level into this one: rows = this level's nodes (CSR), and its
  // transpose, rows = the coarser level's nodes. Scalar weights, applied per component.
  std::vector<std::uint32_t> p_ptr, p_col, r_ptr, r_col;
  std::vector<float> p_w, r_w;
  mutable Vec x, b, d, t;                       // work vectors
  mutable Vec xs, bs;                           // W-cycle: saved x and b (coarse levels only)

  std::size_t bytes() const {
    auto v = [](const auto& c) { return c.capacity() * sizeof(c[0]); };
    return v(node_pos) + v(elems) + v(base) + v(enodes) + v(eptr) + v(kptr) + v(cls) + v(slab) + v(hlam) + v(hmu) + v(ke) + v(free) +
           v(inv_diag) + v(p_ptr) + v(p_col) + v(r_ptr) + v(r_col) + v(p_w) + v(r_w) + v(x) + v(b) + v(d) +
           v(t) + v(xs) + v(bs);
  }
  std::size_t grid_node_of_cell(std::uint32_t e) const {
    const std::size_t i = e % std::uint32_t(nx), rest = e / std::uint32_t(nx);
    const std::size_t j = rest % std::size_t(ny), k = rest / std::size_t(ny);
    return i + nx1 * (j + ny1 * k);
  }
  std::array<int, 3> cell_ijk(std::uint32_t e) const {
    return {int(e % std::uint32_t(nx)), int((e / std::uint32_t(nx)) % std::uint32_t(ny)),
            int(e / (std::uint32_t(nx) * std::uint32_t(ny)))};
  }
  // Writes element p's nodes to out (room for kMaxNodes) and returns their count.
  int element_nodes(std::size_t p, std::uint32_t* out) const {
    if (enodes.empty()) {
      for (int a = 0; a < 8; ++a) {
        const auto c = hex8::corner(a);
        out[a] = std::uint32_t(base[p] + std::size_t(c[0]) + nx1 * (std::size_t(c[1]) + ny1 * std::size_t(c[2])));
      }
      return 8;
    }
    const int n = int(eptr[p + 1] - eptr[p]);
    for (int a = 0; a < n; ++a) out[a] = enodes[eptr[p] + std::size_t(a)];
    return n;
  }
};

void set_grid(Level& L, int nx, int ny, int nz) {
  L.nx = nx, L.ny = ny, L.nz = nz;
  L.nx1 = std::size_t(nx) + 1, L.ny1 = std::size_t(ny) + 1, L.nz1 = std::size_t(nz) + 1;
}

// Fine level skeleton: grid nodes as nodes, active cells as elements.
void init_fine(Level& L, const ElasticProblem& pb) {
  set_grid(L, pb.grid.nx, pb.grid.ny, pb.grid.nz);
  L.nnodes = L.nx1 * L.ny1 * L.nz1;
  L.ndof = 3 * L.nnodes;
  L.matrix_free = true;
  const double h = pb.grid.h;
  for (std::size_t e = 0; e < pb.grid.size(); ++e)
    if (pb.youngs_MPa[e] > 0.0f) {
      L.elems.push_back(std::uint32_t(e));
      L.hlam.push_back(h * hex8::lame_lambda(pb.youngs_MPa[e], pb.poisson[e]));
      L.hmu.push_back(h * hex8::lame_mu(pb.youngs_MPa[e], pb.poisson[e]));
    }
  L.base.resize(L.elems.size());
  for (std::size_t q = 0; q < L.elems.size(); ++q) L.base[q] = std::uint32_t(L.grid_node_of_cell(L.elems[q]));
}

void build_slabs(Level& L) {
  L.slab.assign(std::size_t(L.nz) + 1, 0);
  const std::size_t per_layer = std::size_t(L.nx) * std::size_t(L.ny);
  std::size_t p = 0;
  for (int k = 0; k <= L.nz; ++k) {
    while (p < L.elems.size() && L.elems[p] / per_layer < std::size_t(k)) ++p;
    L.slab[std::size_t(k)] = p;
  }
  L.slab[std::size_t(L.nz)] = L.elems.size();
}

// Runs body(element position, nodes, node count) over the elements in two phases of alternating cell layers:
// elements of layer k only touch nodes of grid layers k and k+1, so concurrently processed layers share
// no node and every node accumulates its contributions in the same order for any thread count.
template <class Body>
void for_elements_colored(const Level& L, int nt, Body&& body) {
  nt = threads_for(L.ndof, nt);
  for (int phase = 0; phase < 2; ++phase) {
    const int layers = (L.nz - phase + 1) / 2;
#pragma omp parallel for schedule(static, 1) num_threads(nt)
    for (int q = 0; q < layers; ++q) {
      const int k = phase + 2 * q;
      std::uint32_t nodes[kMaxNodes];
      for (std::size_t p = L.slab[std::size_t(k)]; p < L.slab[std::size_t(k) + 1]; ++p) {
        const int nn = L.element_nodes(p, nodes);
        body(p, nodes, nn);
      }
    }
  }
}

// Element kernels over a range of elements (FGS_CLONES: one build per vector width, fem/target_clones.hpp).

// Local node with bit bd along direction d and bits s1, s2 along the other two directions (increasing).
constexpr int edge_node(int d, int bd, int s1, int s2) {
  return (bd << d) | (s1 << (d == 0 ? 1 : 0)) | (s2 << (d == 2 ? 1 : 2));
}

// out = W applied along one axis of a 2 x 2 (x lanes) array, W = [ga gb; gb ga] the two linear shape
// functions at the two Gauss points (symmetric, so interpolation and its transpose are the same map).
template <class T, int B>
inline __attribute__((always_inline)) void along(int axis, T ga, T gb, const T (&in)[2][2][B], T (&out)[2][2][B]) {
  #pragma GCC unroll 2
  for (int a = 0; a < 2; ++a)
    #pragma GCC unroll 2
    for (int b = 0; b < 2; ++b)
      for (int l = 0; l < B; ++l)
        out[a][b][l] = ga * in[a][b][l] + gb * (axis == 0 ? in[1 - a][b][l] : in[a][1 - b][l]);
}

// y += sum_e (hl_e K_lambda + hm_e K_mu) x_e for positions [p0, p1) (K_lambda, K_mu of hex8.hpp).
// Sum-factorised element product for a batch of up to B elements at once, one SIMD lane per element:
// the exact 2x2x2-Gauss result of (hl K_lambda + hm K_mu) x_e in about 560 operations per element
// instead of the 2 x 1,152 of the dense 48 x 24 product. On the unit cube the derivative along d of a
// trilinear field is constant along d, so per displacement component c and direction d it is the
// bilinear interpolation, in the other two directions, of the four edge differences along d; the
// stresses at the Gauss points go back the same way (transposed). off: the dof offsets of the
// element's four node pairs (local nodes 2q, 2q+1 are x-neighbours: six contiguous dofs).
template <class T, int B>
inline __attribute__((always_inline)) void fine_body(std::size_t p0, std::size_t p1, const std::uint32_t* base,
                                                     const double* hl, const double* hm,
                                                     const std::size_t* off, const double* x, double* y) {
  const T ga = T(0.5 + 0.5 / std::sqrt(3.0)), gb = T(1) - ga;  // N_s(g) = ga if s == g else gb
  constexpr auto node = edge_node;
  // The small loops are unrolled so that every index but the lane is a compile-time constant, which
  // lets the lane loops vectorise (about 1.6x on the defect model).
  for (std::size_t p = p0; p < p1; p += B) {
    const int n = int(std::min<std::size_t>(B, p1 - p));
    alignas(64) T u[24][B], f[24][B], lam[B], mu[B];
    for (int l = 0; l < B; ++l) {
      const std::size_t q = p + std::size_t(std::min(l, n - 1)), d0 = 3 * std::size_t(base[q]);
      #pragma GCC unroll 8
      for (int r = 0; r < 4; ++r)
        #pragma GCC unroll 8
        for (int i = 0; i < 6; ++i) u[6 * r + i][l] = T(x[d0 + off[r] + std::size_t(i)]);
      lam[l] = l < n ? T(0.125 * hl[q]) : T(0);  // Gauss weight 1/8 folded in; padding lanes add 0
      mu[l] = l < n ? T(0.125 * hm[q]) : T(0);
    }
    // grad[c][d][g][l]: du_c/dx_d at Gauss point g (bits as the nodes).
    alignas(64) T grad[3][3][8][B];
    #pragma GCC unroll 8
    for (int c = 0; c < 3; ++c)
      #pragma GCC unroll 8
      for (int d = 0; d < 3; ++d) {
        T e[2][2][B], h1[2][2][B], v[2][2][B];
        #pragma GCC unroll 8
        for (int s1 = 0; s1 < 2; ++s1)
          #pragma GCC unroll 8
          for (int s2 = 0; s2 < 2; ++s2)
            for (int l = 0; l < B; ++l)
              e[s1][s2][l] = u[3 * node(d, 1, s1, s2) + c][l] - u[3 * node(d, 0, s1, s2) + c][l];
        along(0, ga, gb, e, h1);
        along(1, ga, gb, h1, v);
        #pragma GCC unroll 8
        for (int g1 = 0; g1 < 2; ++g1)
          #pragma GCC unroll 8
          for (int g2 = 0; g2 < 2; ++g2)
            for (int l = 0; l < B; ++l)
              grad[c][d][node(d, 0, g1, g2)][l] = grad[c][d][node(d, 1, g1, g2)][l] = v[g1][g2][l];
      }
    // Stress sigma = lambda tr(grad) I + mu (grad + grad^T), in place (symmetric: both halves).
    #pragma GCC unroll 8
    for (int g = 0; g < 8; ++g)
      for (int l = 0; l < B; ++l) {
        const T tr = lam[l] * (grad[0][0][g][l] + grad[1][1][g][l] + grad[2][2][g][l]);
        const T s01 = mu[l] * (grad[0][1][g][l] + grad[1][0][g][l]);
        const T s02 = mu[l] * (grad[0][2][g][l] + grad[2][0][g][l]);
        const T s12 = mu[l] * (grad[1][2][g][l] + grad[2][1][g][l]);
        #pragma GCC unroll 8
        for (int c = 0; c < 3; ++c) grad[c][c][g][l] = tr + T(2) * mu[l] * grad[c][c][g][l];
        grad[0][1][g][l] = grad[1][0][g][l] = s01;
        grad[0][2][g][l] = grad[2][0][g][l] = s02;
        grad[1][2][g][l] = grad[2][1][g][l] = s12;
      }
    #pragma GCC unroll 8
    for (int i = 0; i < 24; ++i)
      for (int l = 0; l < B; ++l) f[i][l] = T(0);
    // f_(a,c) = sum_g sum_d sigma_cd(g) dN_a/dx_d(g): the transpose of the gradient step.
    #pragma GCC unroll 8
    for (int c = 0; c < 3; ++c)
      #pragma GCC unroll 8
      for (int d = 0; d < 3; ++d) {
        T sg[2][2][B], h1[2][2][B], v[2][2][B];
        #pragma GCC unroll 8
        for (int g1 = 0; g1 < 2; ++g1)
          #pragma GCC unroll 8
          for (int g2 = 0; g2 < 2; ++g2)
            for (int l = 0; l < B; ++l) sg[g1][g2][l] = grad[c][d][node(d, 0, g1, g2)][l] + grad[c][d][node(d, 1, g1, g2)][l];
        along(1, ga, gb, sg, h1);
        along(0, ga, gb, h1, v);
        #pragma GCC unroll 8
        for (int s1 = 0; s1 < 2; ++s1)
          #pragma GCC unroll 8
          for (int s2 = 0; s2 < 2; ++s2)
            for (int l = 0; l < B; ++l) {
              f[3 * node(d, 1, s1, s2) + c][l] += v[s1][s2][l];
              f[3 * node(d, 0, s1, s2) + c][l] -= v[s1][s2][l];
            }
      }
    for (int l = 0; l < n; ++l) {  // in element order: the same sums for any batch split
      const std::size_t d0 = 3 * std::size_t(base[p + std::size_t(l)]);
      #pragma GCC unroll 8
      for (int r = 0; r < 4; ++r)
        #pragma GCC unroll 8
        for (int i = 0; i < 6; ++i) y[d0 + off[r] + std::size_t(i)] += double(f[6 * r + i][l]);
    }
  }
}
FGS_CLONES void fine_kernel(std::size_t p0, std::size_t p1, const std::uint32_t* base, const double* hl,
                            const double* hm, const std::size_t* off, const double* x, double* y) {
  fine_body<double, 8>(p0, p1, base, hl, hm, off, x, y);
}


// Coarse element matrices are stored whole, by columns (entry (row, col) at col * m + row), in single
// precision (coarse levels only precondition). The product then runs down whole columns, vectorised
// over the rows. The packed upper triangle it replaced streamed half the bytes but compiled to scalar
// and shuffle code: the whole matrices cut the 19-update replay of bench/evaluate/README.md from 26.4
// to 22.9 s, while sharing identical matrices (60 % fewer bytes on level 1) had cut it by 3 %. The
// products are bound by instructions, not bytes.
constexpr std::size_t dense_index(int row, int col, int m) { return std::size_t(col) * std::size_t(m) + std::size_t(row); }

constexpr std::size_t dense_size(int m) { return std::size_t(m) * std::size_t(m); }

// t = K xe for one m x m matrix k: t += K(:, j) x_j for j ascending, so each t_r is one chain of
// fused multiply-adds in column order, whatever the vector width.
inline __attribute__((always_inline)) void dense_product(const float* k, int m, const float* xe, float* t) {
  for (int r = 0; r < m; ++r) t[r] = 0.0f;
  for (int j = 0; j < m; ++j) {
    const float* col = k + dense_index(0, j, m);
    const float v = xe[j];
#pragma GCC ivdep
    for (int r = 0; r < m; ++r) t[r] += col[r] * v;
  }
}

// The same for a 24 x 24 matrix (an eight-node element), the column in three vectors of eight.
using Floats8 = float __attribute__((vector_size(32)));
inline __attribute__((always_inline)) void dense_product24(const float* k, const float* xe, float* t) {
  Floats8 t0 = {}, t1 = {}, t2 = {};
#pragma GCC unroll 24
  for (int j = 0; j < 24; ++j) {
    Floats8 c0, c1, c2;
    std::memcpy(&c0, k + 24 * j, sizeof c0);
    std::memcpy(&c1, k + 24 * j + 8, sizeof c1);
    std::memcpy(&c2, k + 24 * j + 16, sizeof c2);
    const float v = xe[j];
    t0 += c0 * v, t1 += c1 * v, t2 += c2 * v;
  }
  std::memcpy(t, &t0, sizeof t0);
  std::memcpy(t + 8, &t1, sizeof t1);
  std::memcpy(t + 16, &t2, sizeof t2);
}

// y += sum_e K_e x_e for positions [p0, p1); element p: nodes en[ep[p], ep[p+1]), matrix at ke + kp[p].
// Eight-node elements (almost all) take the fully unrolled 24 x 24 path.
FGS_CLONES void coarse_kernel(std::size_t p0, std::size_t p1, const std::uint32_t* ep, const std::uint32_t* en,
                              const std::size_t* kp, const float* ke, const double* x, double* y) {
  for (std::size_t p = p0; p < p1; ++p) {
    float xe[3 * kMaxNodes], t[3 * kMaxNodes];
    const std::uint32_t* nodes = en + ep[p];
    const int nn = int(ep[p + 1] - ep[p]);
    const float* k = ke + kp[p];
    for (int a = 0; a < nn; ++a)
      for (int c = 0; c < 3; ++c) xe[3 * a + c] = float(x[3 * std::size_t(nodes[a]) + c]);
    if (nn == 8)
      dense_product24(k, xe, t);
    else
      dense_product(k, 3 * nn, xe, t);
    for (int a = 0; a < nn; ++a)
      for (int c = 0; c < 3; ++c) y[3 * std::size_t(nodes[a]) + c] += double(t[3 * a + c]);
  }
}

// y = A x on the free dofs of level L (x must be 0 on non-free dofs) on exactly nt threads; y = 0
// elsewhere when mask (else y holds the unconstrained product there, for callers that scale by D^-1,
// which is 0 there). The same bits for any nt: layers of one parity run concurrently, the two parities
// one after the other, so every entry sums its elements in one order.
void level_apply_on(const Level& L, const Vec& x, Vec& y, int nt, bool mask = true) {
  y.resize(L.ndof);
  const std::ptrdiff_t n = std::ptrdiff_t(L.ndof);
  const std::array<std::size_t, 4> off = {0, 3 * L.nx1, 3 * L.nx1 * L.ny1, 3 * L.nx1 * (L.ny1 + 1)};
#pragma omp parallel num_threads(nt)
  {
#pragma omp for schedule(static)
    for (std::ptrdiff_t i = 0; i < n; ++i) y[i] = 0.0;
    for (int phase = 0; phase < 2; ++phase) {
      const int layers = (L.nz - phase + 1) / 2;
#pragma omp for schedule(static, 1)
      for (int q = 0; q < layers; ++q) {
        const std::size_t k = std::size_t(phase + 2 * q);
        if (L.matrix_free)
          fine_kernel(L.slab[k], L.slab[k + 1], L.base.data(), L.hlam.data(), L.hmu.data(), off.data(), x.data(),
                      y.data());
        else
          coarse_kernel(L.slab[k], L.slab[k + 1], L.eptr.data(), L.enodes.data(), L.kptr.data(), L.ke.data(), x.data(),
                        y.data());
      }
    }
    if (mask) {
#pragma omp for schedule(static)
      for (std::ptrdiff_t i = 0; i < n; ++i)
        if (!L.free[i]) y[i] = 0.0;
    }
  }
}

// level_apply_on with the thread count a level of this size gets (one below 50 000 dofs).
void level_apply(const Level& L, const Vec& x, Vec& y, int nt, bool mask = true) {
  level_apply_on(L, x, y, threads_for(L.ndof, nt), mask);
}

// Element matrix of level-0 element p, with rows/columns of non-free dofs zeroed.
Matrix24 fine_element_matrix(const Level& L, std::size_t p) {
  Matrix24 k = L.hlam[p] * hex8::unit_lambda_stiffness() + L.hmu[p] * hex8::unit_mu_stiffness();
  std::uint32_t nodes[8];
  L.element_nodes(p, nodes);
  for (int a = 0; a < 8; ++a)
    for (int c = 0; c < 3; ++c)
      if (!L.free[3 * std::size_t(nodes[a]) + std::size_t(c)]) {
        k.row(3 * a + c).setZero();
        k.col(3 * a + c).setZero();
      }
  return k;
}

// Element matrix of element p on any level (coarse ones widened from single precision), 3 x its nodes square.
ElementMatrix element_matrix(const Level& L, std::size_t p) {
  if (L.matrix_free) return fine_element_matrix(L, p);
  const int m = 3 * int(L.eptr[p + 1] - L.eptr[p]);
  ElementMatrix k(m, m);
  const float* e = &L.ke[L.kptr[p]];
  for (int c = 0; c < m; ++c)
    for (int r = 0; r < m; ++r) k(r, c) = double(e[dense_index(r, c, m)]);
  return k;
}

// Diagonal of the level operator, inverted on free dofs; free mask for coarse levels (diag > 0).
void build_diagonal(Level& L, int nt, bool set_free) {
  Vec diag(L.ndof, 0.0);
  const Matrix24& kl = hex8::unit_lambda_stiffness();
  const Matrix24& km = hex8::unit_mu_stiffness();
  for_elements_colored(L, nt, [&](std::size_t p, const std::uint32_t* nodes, int nn) {
    for (int a = 0; a < nn; ++a)
      for (int c = 0; c < 3; ++c) {
        const int l = 3 * a + c;
        const double v = L.matrix_free ? L.hlam[p] * kl(l, l) + L.hmu[p] * km(l, l)
                                       : L.ke[L.kptr[p] + dense_index(l, l, 3 * nn)];
        diag[3 * std::size_t(nodes[a]) + std::size_t(c)] += v;
      }
  });
  if (set_free) {
    // Relative threshold guards against round-off residue on dofs that only see eliminated fine dofs.
    double dmax = 0.0;
    for (double v : diag) dmax = std::max(dmax, v);
    L.free.assign(L.ndof, 0);
    for (std::size_t i = 0; i < L.ndof; ++i) L.free[i] = diag[i] > 1e-14 * dmax;
  }
  L.inv_diag.assign(L.ndof, 0.0);
  L.free_count = 0;
  for (std::size_t i = 0; i < L.ndof; ++i)
    if (L.free[i] && diag[i] > 0.0) {
      L.inv_diag[i] = 1.0 / diag[i];
      ++L.free_count;
    } else {
      L.free[i] = 0;
    }
}

// CSR of (row, col, weight) triplets, ordered by row then col (then weight): a counting sort by row,
// then a sort of each (short) row.
void build_csr(const std::vector<std::tuple<std::uint32_t, std::uint32_t, float>>& t, std::size_t rows,
               std::vector<std::uint32_t>& ptr, std::vector<std::uint32_t>& col, std::vector<float>& w) {
  ptr.assign(rows + 1, 0);
  for (const auto& e : t) ++ptr[std::get<0>(e) + 1];
  for (std::size_t r = 0; r < rows; ++r) ptr[r + 1] += ptr[r];
  std::vector<std::pair<std::uint32_t, float>> entry(t.size());
  std::vector<std::uint32_t> fill(ptr.begin(), ptr.end() - 1);
  for (const auto& e : t) entry[fill[std::get<0>(e)]++] = {std::get<1>(e), std::get<2>(e)};
  col.resize(t.size());
  w.resize(t.size());
  for (std::size_t r = 0; r < rows; ++r) {
    std::sort(entry.begin() + ptr[r], entry.begin() + ptr[r + 1]);
    for (std::uint32_t q = ptr[r]; q < ptr[r + 1]; ++q) col[q] = entry[q].first, w[q] = entry[q].second;
  }
}

// Stores each distinct coarse matrix once; elements with a bitwise identical one share it through kptr.
// Coarse cells of a uniform region (the bone segments, the plate, empty marrow) have the same children,
// properties and summation order, so their Galerkin matrices are equal to the bit: on the defect model at
// 1 mm, 59-67 % of level 1's matrix bytes are such repeats. The kernel then streams fewer bytes and
// computes the same products. The first occurrence (in element order) keeps its place.
void share_identical_matrices(Level& C) {
  const std::size_t nv = C.elems.size();
  std::vector<float> kept;
  kept.reserve(C.ke.size());
  std::unordered_map<std::string_view, std::size_t> first;  // matrix bytes -> offset in kept
  first.reserve(nv);
  std::vector<std::size_t> offset(nv);
  for (std::size_t v = 0; v < nv; ++v) {
    const std::size_t m = dense_size(3 * int(C.eptr[v + 1] - C.eptr[v]));
    const std::string_view bytes(reinterpret_cast<const char*>(&C.ke[C.kptr[v]]), m * sizeof(float));
    const auto [it, inserted] = first.try_emplace(bytes, kept.size());
    if (inserted) kept.insert(kept.end(), C.ke.begin() + std::ptrdiff_t(C.kptr[v]), C.ke.begin() + std::ptrdiff_t(C.kptr[v] + m));
    offset[v] = it->second;
  }
  first.clear();  // its keys view C.ke
  C.ke = std::move(kept);
  C.ke.shrink_to_fit();
  C.kptr = std::move(offset);
}

// Galerkin coarse level from fine level F; fills F's prolongation arrays.
Level coarsen(Level& F, int nt) {
  Level C;
  set_grid(C, (F.nx + 1) / 2, (F.ny + 1) / 2, (F.nz + 1) / 2);
  const std::size_t ncell_f = std::size_t(F.nx) * std::size_t(F.ny) * std::size_t(F.nz);
  std::vector<std::uint32_t> cstart(ncell_f + 1, 0);
  for (std::uint32_t e : F.elems) ++cstart[e + 1];
  for (std::size_t c = 0; c < ncell_f; ++c) cstart[c + 1] += cstart[c];
  const std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

  // 1. Node copies: per coarse grid node, the connected pieces of the fine nodes in its hat support,
  // joined through the active fine elements there; nodes of different stiffness classes are never
  // joined. A copy per piece that has a node with a nonzero trilinear weight.
  std::vector<std::uint32_t> parent(F.nnodes), stamp(F.nnodes, 0), rstamp(F.nnodes, 0), rcopy(F.nnodes),
      pstamp(F.nnodes, 0);
  auto find = [&](std::uint32_t n) {
    while (parent[n] != n) n = parent[n] = parent[parent[n]];
    return n;
  };
  std::vector<std::tuple<std::uint32_t, std::uint32_t, float>> ptrip;
  std::vector<std::uint32_t> list;
  std::uint32_t ncopies = 0, s = 0;
  std::uint32_t nodes[kMaxNodes];
  for (int K = 0; K <= C.nz; ++K)
    for (int J = 0; J <= C.ny; ++J)
      for (int I = 0; I <= C.nx; ++I) {
        ++s;
        list.clear();
        for (int k = std::max(0, 2 * K - 2); k <= std::min(F.nz - 1, 2 * K + 1); ++k)
          for (int j = std::max(0, 2 * J - 2); j <= std::min(F.ny - 1, 2 * J + 1); ++j)
            for (int i = std::max(0, 2 * I - 2); i <= std::min(F.nx - 1, 2 * I + 1); ++i) {
              const std::size_t cell = std::size_t(i) + std::size_t(F.nx) * (std::size_t(j) + std::size_t(F.ny) * std::size_t(k));
              for (std::uint32_t p = cstart[cell]; p < cstart[cell + 1]; ++p) list.push_back(p);
            }
        if (list.empty()) continue;
        for (std::uint32_t p : list) {
          const int nn = F.element_nodes(p, nodes);
          for (int a = 0; a < nn; ++a)
            if (stamp[nodes[a]] != s) stamp[nodes[a]] = s, parent[nodes[a]] = nodes[a];
          std::uint32_t root[2] = {kNone, kNone};  // per class, the piece this element joins
          for (int a = 0; a < nn; ++a) {
            const int cl = F.cls[nodes[a]];
            const std::uint32_t ra = find(nodes[a]);
            if (root[cl] == kNone) root[cl] = ra;
            else if (ra != root[cl]) parent[ra] = root[cl];
          }
        }
        const std::uint32_t grid_node = std::uint32_t(std::size_t(I) + C.nx1 * (std::size_t(J) + C.ny1 * std::size_t(K)));
        for (std::uint32_t p : list) {
          const int nn = F.element_nodes(p, nodes);
          for (int a = 0; a < nn; ++a) {
            const std::uint32_t n = nodes[a];
            if (pstamp[n] == s) continue;
            pstamp[n] = s;
            const std::size_t g = F.node_pos[n];
            const int di = int(g % F.nx1) - 2 * I, dj = int((g / F.nx1) % F.ny1) - 2 * J,
                      dk = int(g / (F.nx1 * F.ny1)) - 2 * K;
            if (std::abs(di) > 1 || std::abs(dj) > 1 || std::abs(dk) > 1) continue;
            const std::uint32_t r = find(n);
            if (rstamp[r] != s) {
              rstamp[r] = s, rcopy[r] = ncopies++;
              C.node_pos.push_back(grid_node);
              C.cls.push_back(F.cls[n]);
            }
            const float w = (di ? 0.5f : 1.0f) * (dj ? 0.5f : 1.0f) * (dk ? 0.5f : 1.0f);
            ptrip.emplace_back(n, rcopy[r], w);
          }
        }
      }
  C.nnodes = ncopies;
  C.ndof = 3 * std::size_t(ncopies);
  build_csr(ptrip, F.nnodes, F.p_ptr, F.p_col, F.p_w);
  for (auto& t : ptrip) std::swap(std::get<0>(t), std::get<1>(t));
  build_csr(ptrip, C.nnodes, F.r_ptr, F.r_col, F.r_w);
  ptrip.clear();
  ptrip.shrink_to_fit();

  // 2. Coarse elements: per coarse cell, one element per distinct set of copies its children interpolate
  // from (the copies in their nodes' prolongation rows, all at corners of the cell), ordered by corner.
  // Without a class split, every corner has one copy: eight nodes in hex8 order.
  auto corner_of = [&](std::uint32_t m, int I, int J, int K) {
    const std::size_t g = C.node_pos[m];
    return int(g % C.nx1) - I + 2 * (int((g / C.nx1) % C.ny1) - J) + 4 * (int(g / (C.nx1 * C.ny1)) - K);
  };
  std::vector<std::uint32_t> vchild, set;
  std::vector<std::uint64_t> keys;  // (corner << 32) | copy
  C.eptr.assign(1, 0);
  for (int K = 0; K < C.nz; ++K)
    for (int J = 0; J < C.ny; ++J)
      for (int I = 0; I < C.nx; ++I) {
        const std::size_t first = C.elems.size();
        for (int c = 0; c < 8; ++c) {
          const auto o = hex8::corner(c);
          const int i = 2 * I + o[0], j = 2 * J + o[1], k = 2 * K + o[2];
          if (i >= F.nx || j >= F.ny || k >= F.nz) continue;
          const std::size_t cell = std::size_t(i) + std::size_t(F.nx) * (std::size_t(j) + std::size_t(F.ny) * std::size_t(k));
          for (std::uint32_t p = cstart[cell]; p < cstart[cell + 1]; ++p) {
            const int nn = F.element_nodes(p, nodes);
            keys.clear();
            for (int a = 0; a < nn; ++a)
              for (std::uint32_t q = F.p_ptr[nodes[a]]; q < F.p_ptr[nodes[a] + 1]; ++q)
                keys.push_back(std::uint64_t(corner_of(F.p_col[q], I, J, K)) << 32 | F.p_col[q]);
            std::sort(keys.begin(), keys.end());
            keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
            set.resize(keys.size());
            for (std::size_t q = 0; q < keys.size(); ++q) set[q] = std::uint32_t(keys[q]);
            std::size_t v = first;
            while (v < C.elems.size() &&
                   !std::equal(set.begin(), set.end(), C.enodes.begin() + C.eptr[v], C.enodes.begin() + C.eptr[v + 1]))
              ++v;
            if (v == C.elems.size()) {
              C.elems.push_back(std::uint32_t(I + C.nx * (J + C.ny * K)));
              C.enodes.insert(C.enodes.end(), set.begin(), set.end());
              C.eptr.push_back(std::uint32_t(C.enodes.size()));
            }
            vchild.push_back(std::uint32_t(v));  // temporarily: owner of child p
            vchild.push_back(p);
          }
        }
      }
  // Group children by owner (a stable counting sort: children keep their visiting order).
  const std::size_t nv = C.elems.size();
  std::vector<std::uint32_t> vptr(nv + 1, 0);
  for (std::size_t q = 0; q < vchild.size(); q += 2) ++vptr[vchild[q] + 1];
  for (std::size_t v = 0; v < nv; ++v) vptr[v + 1] += vptr[v];
  std::vector<std::uint32_t> children(vchild.size() / 2), fill(vptr.begin(), vptr.end() - 1);
  for (std::size_t q = 0; q < vchild.size(); q += 2) children[fill[vchild[q]]++] = vchild[q + 1];
  vchild.clear();
  vchild.shrink_to_fit();
  build_slabs(C);

  // 3. Galerkin matrices K_v = sum over children G^T K_p G. A child of the standard layout (eight nodes
  // in hex8 order under an eight-node coarse element) uses the trilinear tables; any other builds G from
  // its nodes' prolongation rows.
  C.kptr.assign(nv + 1, 0);
  for (std::size_t v = 0; v < nv; ++v) C.kptr[v + 1] = C.kptr[v] + dense_size(3 * int(C.eptr[v + 1] - C.eptr[v]));
  C.ke.assign(C.kptr[nv], 0.0f);
  const auto& tab = child_tables();
#pragma omp parallel for schedule(dynamic, 16) num_threads(nt)
  for (std::ptrdiff_t v = 0; v < std::ptrdiff_t(nv); ++v) {
    const std::uint32_t* vn = &C.enodes[C.eptr[std::size_t(v)]];
    const int nv_nodes = int(C.eptr[std::size_t(v) + 1] - C.eptr[std::size_t(v)]);
    const int m = 3 * nv_nodes;
    ElementMatrix kc = ElementMatrix::Zero(m, m);
    std::uint32_t cn[kMaxNodes];
    for (std::uint32_t q = vptr[std::size_t(v)]; q < vptr[std::size_t(v) + 1]; ++q) {
      const std::uint32_t p = children[q];
      const int nn = F.element_nodes(p, cn);
      const auto cc = F.cell_ijk(F.elems[p]);
      const int c = (cc[0] & 1) + 2 * (cc[1] & 1) + 4 * (cc[2] & 1);
      if (nv_nodes == 8 && nn == 8) {  // standard layout
        if (F.matrix_free) {
          bool all_free = true;
          for (int a = 0; a < 8; ++a)
            for (int d = 0; d < 3; ++d) all_free = all_free && F.free[3 * std::size_t(cn[a]) + std::size_t(d)];
          if (all_free) {
            kc.noalias() += F.hlam[p] * tab.lam[c] + F.hmu[p] * tab.mu[c];
            continue;
          }
        }
        const Matrix24 kf = element_matrix(F, p);
        kc.noalias() += tab.g[c].transpose() * (kf * tab.g[c]);
        continue;
      }
      // G = W (x) I3 with W (nn x nv_nodes) the scalar weights: t = K_p G, then K_v += G^T t, both by
      // the few nonzero weights (G is too sparse for a dense product).
      double w[kMaxNodes][kMaxNodes] = {};
      for (int a = 0; a < nn; ++a)
        for (std::uint32_t r = F.p_ptr[cn[a]]; r < F.p_ptr[cn[a] + 1]; ++r)
          w[a][std::find(vn, vn + nv_nodes, F.p_col[r]) - vn] = F.p_w[r];
      const ElementMatrix kf = element_matrix(F, p);
      ElementMatrix t = ElementMatrix::Zero(3 * nn, m);
      for (int A = 0; A < nv_nodes; ++A)
        for (int a = 0; a < nn; ++a)
          if (w[a][A] != 0.0) t.middleCols<3>(3 * A) += w[a][A] * kf.middleCols<3>(3 * a);
      for (int A = 0; A < nv_nodes; ++A)
        for (int a = 0; a < nn; ++a)
          if (w[a][A] != 0.0) kc.middleRows<3>(3 * A) += w[a][A] * t.middleRows<3>(3 * a);
    }
    float* e = &C.ke[C.kptr[std::size_t(v)]];
    for (int j = 0; j < m; ++j)
      for (int r = 0; r < m; ++r) e[dense_index(r, j, m)] = float(0.5 * (kc(r, j) + kc(j, r)));
  }
  share_identical_matrices(C);
  build_diagonal(C, nt, true);
  return C;
}

// xf += P xc on the free fine dofs.
void prolong_add(const Level& F, const Level& C, const Vec& xc, Vec& xf, int nt) {
  nt = threads_for(F.ndof, nt);
  (void)C;
#pragma omp parallel for schedule(static) num_threads(nt)
  for (std::ptrdiff_t n = 0; n < std::ptrdiff_t(F.nnodes); ++n) {
    double s[3] = {0.0, 0.0, 0.0};
    for (std::uint32_t q = F.p_ptr[std::size_t(n)]; q < F.p_ptr[std::size_t(n) + 1]; ++q) {
      const std::size_t m = F.p_col[q];
      const double w = F.p_w[q];
      for (int d = 0; d < 3; ++d) s[d] += w * xc[3 * m + std::size_t(d)];
    }
    for (int d = 0; d < 3; ++d)
      if (F.free[3 * std::size_t(n) + std::size_t(d)]) xf[3 * std::size_t(n) + std::size_t(d)] += s[d];
  }
}

// rc = P^T rf (rf is 0 on non-free fine dofs), masked by C.free.
void restrict_to(const Level& F, const Level& C, const Vec& rf, Vec& rc, int nt) {
  nt = threads_for(F.ndof, nt);
  rc.resize(C.ndof);
#pragma omp parallel for schedule(static) num_threads(nt)
  for (std::ptrdiff_t m = 0; m < std::ptrdiff_t(C.nnodes); ++m) {
    double s[3] = {0.0, 0.0, 0.0};
    for (std::uint32_t q = F.r_ptr[std::size_t(m)]; q < F.r_ptr[std::size_t(m) + 1]; ++q) {
      const std::size_t n = F.r_col[q];
      const double w = F.r_w[q];
      for (int d = 0; d < 3; ++d) s[d] += w * rf[3 * n + std::size_t(d)];
    }
    for (int d = 0; d < 3; ++d) {
      const std::size_t i = 3 * std::size_t(m) + std::size_t(d);
      rc[i] = C.free[i] ? s[d] : 0.0;
    }
  }
}

// Deterministic pseudo-random value in [-1, 1) for index i (splitmix64).
double hash_unit(std::uint64_t i) {
  std::uint64_t z = i + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return double(z >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

// Largest eigenvalue of D^-1 A by Lanczos (from Jacobi-PCG coefficients), a few steps.
double estimate_lmax(const Level& L, int nt, int steps = 12) {
  const int ntl = threads_for(L.ndof, nt);
  const std::ptrdiff_t n = std::ptrdiff_t(L.ndof);
  Vec r(L.ndof), z(L.ndof), p, q;
  auto scale = [&] {  // z = D^-1 r
#pragma omp parallel for schedule(static) num_threads(ntl)
    for (std::ptrdiff_t i = 0; i < n; ++i) z[i] = L.inv_diag[i] * r[i];
  };
#pragma omp parallel for schedule(static) num_threads(ntl)
  for (std::ptrdiff_t i = 0; i < n; ++i) r[i] = L.free[i] ? hash_unit(std::uint64_t(i)) : 0.0;
  scale();
  p = z;
  double rz = dot(r, z, nt);
  std::vector<double> alpha, beta;
  for (int it = 0; it < steps && rz > 0.0; ++it) {
    level_apply(L, p, q, nt);
    const double pq = dot(p, q, nt);
    if (!(pq > 0.0)) break;
    const double a = rz / pq;
    alpha.push_back(a);
    axpby(-a, q, 1.0, r, nt);
    scale();
    const double rz_new = dot(r, z, nt);
    const double bt = rz_new / rz;
    beta.push_back(bt);
    rz = rz_new;
    axpby(1.0, z, bt, p, nt);
  }
  const int m = int(alpha.size());
  if (m == 0) return 1.0;
  Eigen::MatrixXd t = Eigen::MatrixXd::Zero(m, m);
  for (int i = 0; i < m; ++i) {
    t(i, i) = 1.0 / alpha[i] + (i > 0 ? beta[i - 1] / alpha[i - 1] : 0.0);
    if (i + 1 < m) t(i, i + 1) = t(i + 1, i) = std::sqrt(beta[i]) / alpha[i];
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(t, Eigen::EigenvaluesOnly);
  return eig.eigenvalues()(m - 1);
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
core::Violation SolverOptions::validate() const {
  core::FirstViolation check;
  auto fail = [&check](const char* key, double v, const char* rule) { check.require(false, key, v, rule); };
  if (!(relative_tolerance > 0.0 && relative_tolerance < 1.0))
    fail("relative_tolerance", relative_tolerance, "must be in (0, 1)");
  if (max_iterations < 1) fail("max_iterations", max_iterations, "must be >= 1");
  if (threads < 0) fail("threads", threads, "must be >= 0 (0 = default)");
  if (coarse_max_dofs < 1) fail("coarse_max_dofs", coarse_max_dofs, "must be >= 1");
  if (smoother_degree < 1 || smoother_degree > 8) fail("smoother_degree", smoother_degree, "must be in [1, 8]");
  if (!(smoother_range > 1.0)) fail("smoother_range", smoother_range, "must be > 1");
  if (!(coarse_split_fraction >= 0.0 && coarse_split_fraction <= 1.0))
    fail("coarse_split_fraction", coarse_split_fraction, "must be in [0, 1]");
  if (!(stiff_block_fraction >= 0.0 && stiff_block_fraction <= 1.0))
    fail("stiff_block_fraction", stiff_block_fraction, "must be in [0, 1]");
  if (cycle != Cycle::kV && cycle != Cycle::kW) fail("cycle", double(int(cycle)), "must be kV or kW");
  if (stiff_block_level < 0) fail("stiff_block_level", stiff_block_level, "must be >= 0");
  if (!(stiff_block_max_share > 0.0 && stiff_block_max_share <= 1.0))
    fail("stiff_block_max_share", stiff_block_max_share, "must be in (0, 1]");
  return check.result();
}

void validate_problem(const ElasticProblem& pb) {
  const auto& g = pb.grid;
  auto fail = [](const std::string& key, const std::string& v, const char* rule) {
    throw core::InputError("ElasticProblem", key, v, rule);
  };
  if (g.nx < 1 || g.ny < 1 || g.nz < 1)
    fail("grid", std::to_string(g.nx) + "x" + std::to_string(g.ny) + "x" + std::to_string(g.nz),
         "every dimension must be >= 1");
  if (!(g.h > 0.0) || !std::isfinite(g.h)) fail("grid.h", std::to_string(g.h), "must be > 0");
  if (num_nodes(g) >= (std::size_t(1) << 32)) fail("grid", std::to_string(num_nodes(g)), "too many nodes (>= 2^32)");
  const std::size_t ne = g.size(), nn = num_nodes(g);
  if (pb.youngs_MPa.size() != ne) fail("youngs_MPa", std::to_string(pb.youngs_MPa.size()), "size must be nx*ny*nz");
  if (pb.poisson.size() != ne) fail("poisson", std::to_string(pb.poisson.size()), "size must be nx*ny*nz");
  if (pb.fixed.size() != nn) fail("fixed", std::to_string(pb.fixed.size()), "size must be the node count");
  if (pb.force_N.size() != 3 * nn) fail("force_N", std::to_string(pb.force_N.size()), "size must be 3 x nodes");
  for (std::size_t e = 0; e < ne; ++e) {
    const float E = pb.youngs_MPa[e], nu = pb.poisson[e];
    if (!(E >= 0.0f) || !std::isfinite(E))
      fail("youngs_MPa[" + std::to_string(e) + "]", std::to_string(E), "must be finite and >= 0");
    if (E > 0.0f && !(nu >= 0.0f && nu < 0.5f))
      fail("poisson[" + std::to_string(e) + "]", std::to_string(nu), "must be in [0, 0.5)");
  }
  for (std::size_t i = 0; i < 3 * nn; ++i)
    if (!std::isfinite(pb.force_N[i])) fail("force_N[" + std::to_string(i) + "]", "non-finite", "must be finite");
}

std::vector<double> apply_stiffness(const ElasticProblem& pb, const std::vector<double>& u, int threads) {
  validate_problem(pb);
  const int nt = resolve_threads(threads);
  Level L;
  init_fine(L, pb);
  if (u.size() != L.ndof) throw std::invalid_argument("apply_stiffness: u must have 3 x num_nodes entries");
  build_slabs(L);
  L.free.assign(L.ndof, 1);
  Vec y;
  level_apply(L, u, y, nt);
  return y;
}

PcgResult pcg(const LinearMap& op, const LinearMap& prec, const std::vector<double>& b, std::vector<double>& x,
              double rtol, int max_iterations, int threads) {
  const int nt = resolve_threads(threads);
  const std::size_t n = b.size();
  x.resize(n, 0.0);
  PcgResult res;
  const double bnorm = std::sqrt(dot(b, b, nt));
  if (bnorm == 0.0) {
    std::fill(x.begin(), x.end(), 0.0);
    res.status = core::SolveStatus::kConverged;
    return res;
  }
  Vec r, z, p, q;
  op(x, q);
  r = b;
  axpby(-1.0, q, 1.0, r, nt);
  double rnorm = std::sqrt(dot(r, r, nt));
  res.relative_residual = rnorm / bnorm;
  if (rnorm <= rtol * bnorm) {
    res.status = core::SolveStatus::kConverged;
    return res;
  }
  prec(r, z);
  p = z;
  double rz = dot(r, z, nt);
  for (int it = 1; it <= max_iterations; ++it) {
    op(p, q);
    const double pq = dot(p, q, nt);
    if (!(pq > 0.0) || !(rz > 0.0)) {
      res.status = core::SolveStatus::kInfeasible;
      res.iterations = it - 1;
      return res;
    }
    const double alpha = rz / pq;
    rnorm = std::sqrt(cg_update(alpha, p, q, x, r, nt));
    res.iterations = it;
    res.relative_residual = rnorm / bnorm;
    if (rnorm <= rtol * bnorm) {
      res.status = core::SolveStatus::kConverged;
      return res;
    }
    prec(r, z);
    const double rz_new = dot(r, z, nt);
    const double beta = rz_new / rz;
    rz = rz_new;
    axpby(1.0, z, beta, p, nt);
  }
  res.status = core::SolveStatus::kNotConverged;
  return res;
}

// ---------------------------------------------------------------------------------------------------
struct ElasticSolver::Impl {
  SolverOptions opt;
  int nt = 1;
  double h = 0.0;
  std::vector<Level> levels;  // levels[0] = fine
  Vec force;                  // masked right-hand side
  using Cholmod = Eigen::CholmodDecomposition<Eigen::SparseMatrix<double>, Eigen::Lower>;
  std::unique_ptr<Cholmod> coarse;
  std::vector<std::int64_t> coarse_index;  // coarsest dof -> compact index or -1
  mutable Eigen::VectorXd cb, cx;
  std::size_t coarse_bytes = 0;
  bool coarse_ok = true;
  double setup_s = 0.0;
  // Fine-level stiff-body block: its fine dofs (increasing), the fine dof -> block index map, the fine
  // elements touching it (positions, increasing) and the factor of A restricted to the block.
  std::vector<std::uint32_t> blk_dofs, blk_elems;
  std::vector<std::int32_t> blk_index;
  std::unique_ptr<Cholmod> blk;
  std::size_t blk_bytes = 0, blk_level = 0;
  mutable Eigen::VectorXd blk_r, blk_x;
  // precondition(): work handed in to run beside the cycle's single-threaded coarse levels (null: none),
  // and whether it is running now.
  mutable const std::function<void()>* beside = nullptr;
  mutable std::atomic<bool> beside_running{false};

  // Threads of the cycle's products on level L. A level below 50 000 dofs runs on one thread while the
  // work beside the coarse levels has the second core, and on all threads once that work is done (or when
  // there is none) if it has at least kSharedCoarseDofs: its products are long enough to pay for the
  // fork. The products' bits do not depend on the count.
  int product_threads(const Level& L) const {
    if (threads_for(L.ndof, nt) > 1) return nt;
    return L.ndof >= kSharedCoarseDofs && !beside_running.load(std::memory_order_acquire) ? nt : 1;
  }

  void build(const ElasticProblem& pb) {
    const auto t0 = std::chrono::steady_clock::now();
    h = pb.grid.h;
    Level L;
    init_fine(L, pb);
    build_slabs(L);
    L.node_pos.resize(L.nnodes);
    for (std::size_t n = 0; n < L.nnodes; ++n) L.node_pos[n] = std::uint32_t(n);
    // Free dofs: not fixed, on a node of an active element.
    std::vector<std::uint8_t> node_active(L.nnodes, 0);
    for (std::size_t p = 0; p < L.elems.size(); ++p) {
      std::uint32_t nodes[kMaxNodes];
      const int nn = L.element_nodes(p, nodes);
      for (int a = 0; a < nn; ++a) node_active[nodes[a]] = 1;
    }
    L.free.assign(L.ndof, 0);
    for (std::size_t n = 0; n < node_active.size(); ++n)
      for (int c = 0; c < 3; ++c) L.free[3 * n + c] = node_active[n] && !((pb.fixed[n] >> c) & 1);
    build_diagonal(L, nt, false);
    // Stiffness classes for the coarse spaces (SolverOptions::coarse_split_fraction).
    L.cls.assign(L.nnodes, 0);
    if (opt.coarse_split_fraction > 0.0) {
      float emax = 0.0f;
      for (std::uint32_t e : L.elems) emax = std::max(emax, pb.youngs_MPa[e]);
      const float threshold = float(opt.coarse_split_fraction) * emax;
      for (std::size_t p = 0; p < L.elems.size(); ++p)
        if (pb.youngs_MPa[L.elems[p]] >= threshold) {
          std::uint32_t nodes[kMaxNodes];
          const int nn = L.element_nodes(p, nodes);
          for (int a = 0; a < nn; ++a) L.cls[nodes[a]] = 1;
        }
    }
    force.assign(L.ndof, 0.0);
    for (std::size_t i = 0; i < L.ndof; ++i) force[i] = L.free[i] ? pb.force_N[i] : 0.0;
    levels.push_back(std::move(L));

    if (opt.preconditioner == Preconditioner::kMultigrid) {
      while (levels.back().free_count > std::size_t(opt.coarse_max_dofs) && levels.size() < 16) {
        Level& F = levels.back();
        if (F.nx == 1 && F.ny == 1 && F.nz == 1) break;
        const std::size_t fine_free = F.free_count;
        Level C = coarsen(F, nt);
        const bool stalled = 4 * C.free_count > 3 * fine_free;  // coarsening no longer pays
        levels.push_back(std::move(C));
        if (stalled) break;
      }
      for (std::size_t l = 0; l + 1 < levels.size(); ++l) levels[l].lmax = estimate_lmax(levels[l], nt);
      factor_coarsest();
      build_stiff_block(pb);
      for (auto& lv : levels) {
        lv.x.resize(lv.ndof), lv.b.resize(lv.ndof);
        if (&lv != &levels.back()) lv.d.resize(lv.ndof), lv.t.resize(lv.ndof);
        if (opt.cycle == Cycle::kW && &lv != &levels.front() && &lv != &levels.back())
          lv.xs.resize(lv.ndof), lv.bs.resize(lv.ndof);
      }
    }
    setup_s = seconds_since(t0);
  }

  void factor_coarsest() {
    Level& L = levels.back();
    coarse_index.assign(L.ndof, -1);
    std::int64_t m = 0;
    for (std::size_t i = 0; i < L.ndof; ++i)
      if (L.free[i]) coarse_index[i] = m++;
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(L.elems.size() * 300 + std::size_t(m));
    for (std::size_t p = 0; p < L.elems.size(); ++p) {
      std::uint32_t nodes[kMaxNodes];
      const int nn = L.element_nodes(p, nodes), m = 3 * nn;
      // On a one-level hierarchy this is the fine grid itself, in double precision (an exact solve).
      const ElementMatrix ke = element_matrix(L, p);
      std::array<std::int64_t, 3 * kMaxNodes> id;
      for (int a = 0; a < nn; ++a)
        for (int c = 0; c < 3; ++c) id[3 * a + c] = coarse_index[3 * std::size_t(nodes[a]) + std::size_t(c)];
      for (int bcol = 0; bcol < m; ++bcol)
        for (int arow = 0; arow < m; ++arow)
          if (id[arow] >= 0 && id[bcol] >= 0 && id[arow] >= id[bcol] && ke(arow, bcol) != 0.0)
            trip.emplace_back(int(id[arow]), int(id[bcol]), ke(arow, bcol));
    }
    Eigen::SparseMatrix<double> base(m, m);
    base.setFromTriplets(trip.begin(), trip.end());
    // A small relative diagonal shift keeps the factorisation defined if the Galerkin operator is
    // singular on a direction that prolongation maps to zero (harmless: that direction never reaches
    // the fine grid), or slightly indefinite because the coarse matrices are rounded to single
    // precision (at contrasts of 1e8 and more the rounding of the stiff entries exceeds the soft
    // eigenvalues). The smallest shift that factors is kept.
    for (double shift : {1e-10, 1e-7, 1e-5}) {
      Eigen::SparseMatrix<double> a = base;
      for (std::size_t i = 0; i < L.ndof; ++i)
        if (coarse_index[i] >= 0) a.coeffRef(coarse_index[i], coarse_index[i]) += shift / L.inv_diag[i];
      coarse = std::make_unique<Cholmod>();
      coarse->setMode(Eigen::CholmodSimplicialLLt);
      coarse->cholmod().print = 0;  // a failed try is expected and retried: no warning on stderr
      analyse_pattern(*coarse, a);
      coarse->factorize(a);
      coarse_ok = coarse->info() == Eigen::Success;
      if (coarse_ok) break;
    }
    coarse_bytes = std::size_t(coarse->cholmod().memory_inuse) + std::size_t(base.nonZeros()) * 12;
    cb.resize(m), cx.resize(m);
  }

  // The stiff-body block (see SolverOptions::stiff_block_fraction) on level blk_level: stiff fine
  // nodes touch a stiff element; a coarse node is stiff if it interpolates onto a stiff finer node.
  void build_stiff_block(const ElasticProblem& pb) {
    const Level& F = levels[0];
    if (!(opt.stiff_block_fraction > 0.0) || F.elems.empty()) return;
    blk_level = std::size_t(opt.stiff_block_level);
    if (blk_level + 1 >= levels.size()) return;  // not on the coarsest level (solved exactly anyway)
    float emax = 0.0f;
    for (std::uint32_t e : F.elems) emax = std::max(emax, pb.youngs_MPa[e]);
    const float threshold = float(opt.stiff_block_fraction) * emax;
    std::vector<std::uint8_t> stiff_node(F.nnodes, 0);
    std::uint32_t nodes[kMaxNodes];
    for (std::size_t p = 0; p < F.elems.size(); ++p)
      if (pb.youngs_MPa[F.elems[p]] >= threshold) {
        const int nn = F.element_nodes(p, nodes);
        for (int a = 0; a < nn; ++a) stiff_node[nodes[a]] = 1;
      }
    for (std::size_t l = 0; l < blk_level; ++l) {
      const Level& A = levels[l];
      std::vector<std::uint8_t> coarse(levels[l + 1].nnodes, 0);
      for (std::size_t m = 0; m < coarse.size(); ++m)
        for (std::uint32_t q = A.r_ptr[m]; q < A.r_ptr[m + 1] && !coarse[m]; ++q)
          coarse[m] = A.r_w[q] != 0.0f && stiff_node[A.r_col[q]];
      stiff_node = std::move(coarse);
    }
    const Level& L = levels[blk_level];
    blk_index.assign(L.ndof, -1);
    for (std::size_t n = 0; n < L.nnodes; ++n)
      if (stiff_node[n])
        for (int c = 0; c < 3; ++c)
          if (L.free[3 * n + std::size_t(c)]) {
            blk_index[3 * n + std::size_t(c)] = std::int32_t(blk_dofs.size());
            blk_dofs.push_back(std::uint32_t(3 * n + std::size_t(c)));
          }
    const std::size_t m = blk_dofs.size();
    if (m == 0 || double(m) > opt.stiff_block_max_share * double(L.free_count)) {
      blk_dofs.clear(), blk_index.clear();
      blk_dofs.shrink_to_fit(), blk_index.shrink_to_fit();
      return;
    }
    for (std::size_t p = 0; p < L.elems.size(); ++p) {
      const int nn = L.element_nodes(p, nodes);
      bool touches = false;
      for (int a = 0; a < nn && !touches; ++a) touches = stiff_node[nodes[a]] != 0;
      if (touches) blk_elems.push_back(std::uint32_t(p));
    }
    // Lower triangle of A_BB from the element matrices (duplicates are summed by setFromTriplets).
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(blk_elems.size() * 300);
    for (std::uint32_t p : blk_elems) {
      const ElementMatrix ke = element_matrix(L, p);
      const int nn = L.element_nodes(p, nodes), m = 3 * nn;
      std::array<std::int32_t, 3 * kMaxNodes> id;
      for (int a = 0; a < nn; ++a)
        for (int c = 0; c < 3; ++c) id[3 * a + c] = blk_index[3 * std::size_t(nodes[a]) + std::size_t(c)];
      for (int bcol = 0; bcol < m; ++bcol)
        for (int arow = 0; arow < m; ++arow)
          if (id[arow] >= 0 && id[bcol] >= 0 && id[arow] >= id[bcol] && ke(arow, bcol) != 0.0)
            trip.emplace_back(id[arow], id[bcol], ke(arow, bcol));
    }
    Eigen::SparseMatrix<double> a(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(m));
    a.setFromTriplets(trip.begin(), trip.end());
    trip.clear();
    trip.shrink_to_fit();
    blk = std::make_unique<Cholmod>();
    blk->setMode(Eigen::CholmodSupernodalLLt);
    core::use_single_threaded_blas();
    analyse_pattern(*blk, a);
    blk->factorize(a);
    if (blk->info() != Eigen::Success) {
      blk.reset();
      blk_dofs.clear(), blk_index.clear(), blk_elems.clear();
      return;
    }
    blk_bytes = std::size_t(blk->cholmod().memory_inuse) + (blk_dofs.capacity() + blk_elems.capacity()) * 4 +
                blk_index.capacity() * 4 + 2 * m * 8;
    blk_r.resize(std::int64_t(m)), blk_x.resize(std::int64_t(m));
  }

  // On level blk_level: x += R^T A_BB^-1 R (b - A x) on the stiff-body block (exact block solve).
  void stiff_block_correct() const {
    if (!blk) return;
    const Level& L = levels[blk_level];
    for (std::size_t i = 0; i < blk_dofs.size(); ++i) blk_r[std::int64_t(i)] = L.b[blk_dofs[i]];
    std::uint32_t nodes[kMaxNodes];
    for (std::uint32_t p : blk_elems) {  // blk_r -= (A x) on the block rows
      const int nn = L.element_nodes(p, nodes);
      ElementVector xe(3 * nn);
      for (int a = 0; a < nn; ++a)
        for (int c = 0; c < 3; ++c) xe(3 * a + c) = L.x[3 * std::size_t(nodes[a]) + std::size_t(c)];
      const ElementVector t = element_matrix(L, p) * xe;
      for (int a = 0; a < nn; ++a)
        for (int c = 0; c < 3; ++c) {
          const std::int32_t q = blk_index[3 * std::size_t(nodes[a]) + std::size_t(c)];
          if (q >= 0) blk_r[q] -= t(3 * a + c);
        }
    }
    blk_x = blk->solve(blk_r);
    for (std::size_t i = 0; i < blk_dofs.size(); ++i) L.x[blk_dofs[i]] += blk_x[std::int64_t(i)];
  }

  void chebyshev(std::size_t l, bool zero_init) const {
    const Level& L = levels[l];
    const int nt = threads_for(L.ndof, this->nt);
    const double hi = 1.1 * L.lmax, lo = L.lmax / opt.smoother_range;
    const double theta = 0.5 * (hi + lo), delta = 0.5 * (hi - lo);
    const std::ptrdiff_t n = std::ptrdiff_t(L.ndof);
    // Each step is one operator application and one fused pass: d = c1 d + c2 D^-1 (b - A x); x += d.
    // The products are left unmasked: D^-1 is 0 on non-free dofs.
    const double sigma = theta / delta;
    double rho = 1.0 / sigma;
    if (zero_init) {
#pragma omp parallel for schedule(static) num_threads(nt)
      for (std::ptrdiff_t i = 0; i < n; ++i) L.d[i] = (L.inv_diag[i] * L.b[i]) / theta, L.x[i] = L.d[i];
    } else {
      level_apply_on(L, L.x, L.t, product_threads(L), false);
#pragma omp parallel for schedule(static) num_threads(nt)
      for (std::ptrdiff_t i = 0; i < n; ++i) {
        L.d[i] = (L.inv_diag[i] * (L.b[i] - L.t[i])) / theta;
        L.x[i] += L.d[i];
      }
    }
    for (int k = 2; k <= opt.smoother_degree; ++k) {
      level_apply_on(L, L.x, L.t, product_threads(L), false);
      const double rho_new = 1.0 / (2.0 * sigma - rho);
      const double c1 = rho_new * rho, c2 = 2.0 * rho_new / delta;
#pragma omp parallel for schedule(static) num_threads(nt)
      for (std::ptrdiff_t i = 0; i < n; ++i) {
        L.d[i] = c1 * L.d[i] + c2 * (L.inv_diag[i] * (L.b[i] - L.t[i]));
        L.x[i] += L.d[i];
      }
      rho = rho_new;
    }
  }

  // levels[l].x = V-cycle(levels[l].b)
  void vcycle(std::size_t l) const {
    const Level& L = levels[l];
    if (l + 1 == levels.size()) {
      for (std::size_t i = 0; i < L.ndof; ++i)
        if (coarse_index[i] >= 0) cb(coarse_index[i]) = L.b[i];
      cx = coarse_ok ? Eigen::VectorXd(coarse->solve(cb)) : cb;
      for (std::size_t i = 0; i < L.ndof; ++i) L.x[i] = coarse_index[i] >= 0 ? cx(coarse_index[i]) : 0.0;
      return;
    }
    chebyshev(l, true);
    if (blk && l == blk_level) stiff_block_correct();
    level_apply_on(L, L.x, L.t, product_threads(L));
    axpby(1.0, L.b, -1.0, L.t, nt);  // t = b - A x
    const Level& C = levels[l + 1];
    restrict_to(L, C, L.t, C.b, nt);
    // Below this level the cycle runs on one thread: a second core takes the work handed in meanwhile.
    std::thread side;
    if (beside && threads_for(L.ndof, this->nt) > 1 && threads_for(C.ndof, this->nt) == 1) {
      beside_running.store(true, std::memory_order_release);
      side = std::thread([this, work = beside] {
        (*work)();
        beside_running.store(false, std::memory_order_release);
      });
      beside = nullptr;
    }
    vcycle(l + 1);
    if (opt.cycle == Cycle::kW && l + 2 < levels.size()) {
      // Second coarse cycle on the remaining coarse residual: x_c += V(b_c - A_c x_c).
      const int ntc = threads_for(C.ndof, nt);
      C.xs = C.x, C.bs = C.b;
      level_apply_on(C, C.x, C.t, product_threads(C));
      axpby(1.0, C.bs, -1.0, C.t, ntc);
      std::swap(C.b, C.t);
      vcycle(l + 1);
      axpby(1.0, C.xs, 1.0, C.x, ntc);
      std::swap(C.b, C.t);
      C.b = C.bs;
    }
    if (side.joinable()) side.join();
    prolong_add(L, C, C.x, L.x, nt);
    if (blk && l == blk_level) stiff_block_correct();
    chebyshev(l, false);
  }

  void precondition(const Vec& in, Vec& out, const std::function<void()>* beside_coarse = nullptr) const {
    const Level& F = levels[0];
    const int nt = threads_for(F.ndof, this->nt);
    out.resize(F.ndof);
    if (opt.preconditioner == Preconditioner::kJacobi) {
#pragma omp parallel for schedule(static) num_threads(nt)
      for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(F.ndof); ++i) out[i] = F.inv_diag[i] * in[i];
      if (beside_coarse) (*beside_coarse)();
      return;
    }
#pragma omp parallel for schedule(static) num_threads(nt)
    for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(F.ndof); ++i) F.b[i] = F.free[i] ? in[i] : 0.0;
    beside = beside_coarse;
    vcycle(0);
    out = F.x;
    // No single-threaded coarse level (or one thread): the work runs after the cycle.
    if (beside) std::exchange(beside, nullptr)->operator()();
  }

  void apply(const Vec& in, Vec& out) const {
    const Level& F = levels[0];
    Vec masked(in.size());
    for (std::size_t i = 0; i < in.size(); ++i) masked[i] = F.free[i] ? in[i] : 0.0;
    level_apply(F, masked, out, nt);
  }

  double galerkin_defect() const {
    double worst = 0.0;
    for (std::size_t l = 1; l < levels.size(); ++l) {
      const Level &F = levels[l - 1], &C = levels[l];
      Vec xc(C.ndof), xf(F.ndof, 0.0), yf, ya, yb;
      for (std::size_t i = 0; i < C.ndof; ++i) xc[i] = C.free[i] ? hash_unit(i + 7919 * l) : 0.0;
      prolong_add(F, C, xc, xf, nt);
      level_apply(F, xf, yf, nt);
      restrict_to(F, C, yf, yb, nt);
      level_apply(C, xc, ya, nt);
      double d = 0.0, n = 0.0;
      for (std::size_t i = 0; i < C.ndof; ++i) d += (ya[i] - yb[i]) * (ya[i] - yb[i]), n += yb[i] * yb[i];
      if (n > 0.0) worst = std::max(worst, std::sqrt(d / n));
    }
    return worst;
  }

  int max_coarse_element_nodes() const {
    int most = 0;
    for (std::size_t l = 1; l < levels.size(); ++l)
      for (std::size_t p = 0; p + 1 < levels[l].eptr.size(); ++p)
        most = std::max(most, int(levels[l].eptr[p + 1] - levels[l].eptr[p]));
    return most;
  }

  std::size_t bytes() const {
    std::size_t s = force.capacity() * 8 + coarse_bytes + coarse_index.capacity() * 8 + blk_bytes;
    for (const auto& lv : levels) s += lv.bytes();
    return s;
  }
};

ElasticSolver::ElasticSolver(const ElasticProblem& problem, SolverOptions options) : impl_(std::make_unique<Impl>()) {
  core::throw_if_broken(options.validate(), "SolverOptions");
  validate_problem(problem);
  impl_->opt = options;
  impl_->nt = resolve_threads(options.threads);
  impl_->build(problem);
}
ElasticSolver::~ElasticSolver() = default;
ElasticSolver::ElasticSolver(ElasticSolver&&) noexcept = default;
ElasticSolver& ElasticSolver::operator=(ElasticSolver&&) noexcept = default;

ElasticSolution ElasticSolver::solve(const std::vector<double>* initial_guess) const {
  const Impl& m = *impl_;
  const Level& F = m.levels[0];
  ElasticSolution sol;
  sol.setup_s = m.setup_s;
  sol.levels = int(m.levels.size());
  sol.free_dofs = F.free_count;
  sol.stiff_block_dofs = m.blk_dofs.size();
  const auto t0 = std::chrono::steady_clock::now();
  Vec x(F.ndof, 0.0);
  if (initial_guess) {
    if (initial_guess->size() != F.ndof)
      throw std::invalid_argument("ElasticSolver::solve: initial guess must have 3 x num_nodes entries");
    for (std::size_t i = 0; i < F.ndof; ++i) x[i] = F.free[i] ? (*initial_guess)[i] : 0.0;
  }
  if (m.opt.preconditioner == Preconditioner::kMultigrid && !m.coarse_ok) {
    sol.status = core::SolveStatus::kInfeasible;
    sol.displacement_mm = std::move(x);
    return sol;
  }
  const LinearMap op = [&](const Vec& in, Vec& out) { level_apply(F, in, out, m.nt); };
  const LinearMap pre = [&](const Vec& in, Vec& out) { m.precondition(in, out); };
  // PCG stops on its recursive residual. When the true one misses the tolerance, PCG restarts from x
  // (at most twice); the result counts as converged if the true residual is then within the rounding
  // allowance min(1e3 tol, sqrt(tol)) (a 1e6 contrast sets a floor near 1e-9), and not otherwise (an
  // inconsistent singular system, whose recursive residual can fall while the true one cannot).
  const double fn = std::sqrt(dot(m.force, m.force, m.nt));
  Vec kx;
  auto true_residual = [&] {
    level_apply(F, x, kx, m.nt);
    axpby(1.0, m.force, -1.0, kx, m.nt);
    return fn > 0.0 ? std::sqrt(dot(kx, kx, m.nt)) / fn : 0.0;
  };
  sol.status = core::SolveStatus::kNotConverged;
  for (int attempt = 0; attempt < 3 && sol.iterations < m.opt.max_iterations; ++attempt) {
    const PcgResult r =
        pcg(op, pre, m.force, x, m.opt.relative_tolerance, m.opt.max_iterations - sol.iterations, m.nt);
    sol.iterations += r.iterations;
    sol.relative_residual = true_residual();
    sol.status = r.status;
    if (r.status != core::SolveStatus::kConverged) break;
    if (sol.relative_residual <= m.opt.relative_tolerance) break;
    sol.status = core::SolveStatus::kNotConverged;
  }
  const double tol = m.opt.relative_tolerance;
  if (sol.status == core::SolveStatus::kNotConverged && sol.relative_residual <= std::min(1e3 * tol, std::sqrt(tol)) &&
      sol.iterations > 0 && sol.iterations < m.opt.max_iterations)
    sol.status = core::SolveStatus::kConverged;
  sol.solve_s = seconds_since(t0);
  sol.memory_bytes = m.bytes() + 6 * F.ndof * sizeof(double);  // + PCG vectors x, r, z, p, q, residual
  sol.displacement_mm = std::move(x);
  return sol;
}

void ElasticSolver::apply_operator(const std::vector<double>& in, std::vector<double>& out) const {
  impl_->apply(in, out);
}
void ElasticSolver::apply_preconditioner(const std::vector<double>& in, std::vector<double>& out) const {
  impl_->precondition(in, out);
}
void ElasticSolver::apply_preconditioner(const std::vector<double>& in, std::vector<double>& out,
                                         const std::function<void()>& beside_coarse) const {
  impl_->precondition(in, out, &beside_coarse);
}
const std::vector<std::uint8_t>& ElasticSolver::free_dofs() const { return impl_->levels[0].free; }
double ElasticSolver::setup_seconds() const { return impl_->setup_s; }
int ElasticSolver::levels() const { return int(impl_->levels.size()); }
std::size_t ElasticSolver::memory_bytes() const { return impl_->bytes(); }
std::size_t ElasticSolver::stiff_block_dofs() const { return impl_->blk_dofs.size(); }
double ElasticSolver::galerkin_defect() const { return impl_->galerkin_defect(); }
int ElasticSolver::max_coarse_element_nodes() const { return impl_->max_coarse_element_nodes(); }

ElasticSolution solve_elastic(const ElasticProblem& problem, const SolverOptions& options,
                              const std::vector<double>* initial_guess) {
  return ElasticSolver(problem, options).solve(initial_guess);
}

}  // namespace fgs::fem
