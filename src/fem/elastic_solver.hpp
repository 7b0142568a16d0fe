#pragma once
/// Linear elastic solve K u = f on the voxel problem of problem.hpp: preconditioned conjugate gradients
/// with either a geometric multigrid cycle (W by default) or Jacobi as the preconditioner.
///
/// Multigrid: level 0 is the fine grid, applied matrix-free element by element (per element only
/// h*lambda and h*mu are stored; Ke = h (lambda K_lambda + mu K_mu), hex8.hpp), by sum factorisation
/// at the Gauss points, eight elements per SIMD vector. Each coarser level halves
/// the cell counts (rounded up: an odd grid is padded with a virtual void layer). Its nodes are copies of
/// the coarse grid nodes, one per connected piece of the fine nodes inside the node's trilinear hat
/// support (joined through the active fine elements there), so bodies separated by a thin void (a plate
/// beside a bone) are not glued together by the coarse space. Nodes of different stiffness classes are
/// never joined (SolverOptions::coarse_split_fraction), so the stiffest bodies (a steel plate and its
/// screws) get coarse copies of their own, apart from the tissue on them. Prolongation is trilinear
/// interpolation onto those copies; the coarse operator is the Galerkin product P^T A P, stored per
/// coarse element (a coarse cell and the copies its fine elements interpolate from: eight in hex8 order,
/// up to sixteen where both classes meet; a fine element always lies inside one coarse cell).
/// Chebyshev(Jacobi) smoothing, symmetric W- or V-cycle, CHOLMOD (simplicial LL^T) on the coarsest level.
/// The coarse matrices are stored whole in single precision, by columns, each distinct one once (elements
/// of a uniform region share theirs), and applied in single precision (they only precondition); the fine
/// level and PCG stay double. Levels below 50 000 dofs run on one thread while work handed to
/// apply_preconditioner runs beside them, and their products on all threads otherwise.
/// On one level (the fine one by default) an optional stiff-body block (the dofs around the stiffest
/// elements, e.g. a steel plate and screws) is solved exactly between the Chebyshev smoother and the
/// coarse correction, in mirrored order after it, so the cycle stays symmetric positive definite.
///
/// Eliminated dofs: every fixed component and every component of a node that touches no active element
/// (youngs_MPa > 0). They stay exactly 0 in the solution; forces applied there are ignored (reactions).
/// Parallel loops use OpenMP with fixed work partitions and fixed-order reductions, so the result is
/// bitwise identical whatever the thread count.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "core/error.hpp"
#include "fem/problem.hpp"
#include "core/violation.hpp"

namespace fgs::fem {

/// Preconditioner of the conjugate-gradient iteration.
enum class Preconditioner { kMultigrid, kJacobi };

/// Multigrid cycle: V (one coarse correction per level) or W (two, the second on the remaining
/// coarse residual; symmetric as well, costlier on the coarse levels). W is the default: with the class
/// split coarse spaces (SolverOptions::coarse_split_fraction) the deeper levels solve the first coarse
/// level's problem poorly in a V-cycle, and W recovers most of the two-grid rate. On the defect model
/// at 1.0 / 0.5 / 0.4 mm: V 33 / 53 / 82 iterations, W 20 / 25 / 45; at 0.5 mm W took 4.5-4.7 s
/// against 5.2-5.3 s for V in one comparison (bench/fem/README.md).
enum class Cycle { kV, kW };

/// Options of the elastic solver; validate() returns the first rule broken (keys: the member names).
struct SolverOptions {
  Preconditioner preconditioner = Preconditioner::kMultigrid;
  double relative_tolerance = 1e-8;  ///< stop when |f - K u| <= tol |f| (Euclidean, free dofs), in (0, 1)
  int max_iterations = 5000;         ///< >= 1
  int threads = 0;                   ///< OpenMP threads, 0 = the OpenMP default
  int coarse_max_dofs = 3000;        ///< coarsen until a level has at most this many free dofs, >= 1
  Cycle cycle = Cycle::kW;           ///< multigrid cycle
  int smoother_degree = 2;           ///< Chebyshev polynomial degree per smoothing step, in [1, 8]
  double smoother_range = 20.0;      ///< Chebyshev interval [lmax/range, 1.1 lmax] of D^-1 A, > 1
  /// Coarse spaces split by stiffness class: a fine node is stiff if it touches an element with
  /// E >= coarse_split_fraction * max E (the steel plate and its screws, including elements at least
  /// 60 % steel; titanium, at 0.58 of 316L, is not), and a coarse node gets separate copies for the stiff
  /// and the other fine nodes of its hat support, so the coarse spaces can bend the plate without dragging
  /// the soft tissue on it (and move the tissue without bending the plate). Coarse elements touching both
  /// classes have up to 16 nodes. On the defect model at 0.5 mm, with the W-cycle: 25 iterations and
  /// 3.9-4.0 s against 78 and 5.6-5.8 s for the unsplit V-cycle; at 0.4 mm about equal time, at 1.0 mm
  /// 0.1 s slower; poroelastic updates at 1.0 mm need about a quarter fewer MINRES iterations, for about
  /// the same time (bench/fem/README.md).
  /// 0 disables the split (one class); in [0, 1].
  double coarse_split_fraction = 0.6;
  /// Stiff-body block smoother on the fine level (multigrid only): the free dofs of every node that
  /// touches an element with E >= stiff_block_fraction * max E form one block, solved exactly (CHOLMOD)
  /// after the pre-smoother and before the post-smoother. It targets thin stiff bodies (a steel plate
  /// and its screws) whose bending the coarse trilinear spaces represent poorly. 0 disables it (the
  /// default: on the defect model at 0.5 mm, with the unsplit V-cycle, it cut the iterations 78 -> 38,
  /// but the solve took 15.4 s instead of 5.2 s; on coarse level 2, 78 -> 63 for 5.7 s;
  /// bench/fem/README.md);
  /// in [0, 1]. The block is factored supernodally.
  double stiff_block_fraction = 0.0;
  /// The block is skipped when it would hold more than this fraction of its level's free dofs, in (0, 1].
  double stiff_block_max_share = 0.25;
  /// Multigrid level of the block: 0 = the fine grid; l > 0 = the l-th coarse level, whose stiff nodes
  /// are those interpolating onto stiff finer ones (a block 8^l times smaller). >= 0; no block on the
  /// coarsest level (solved exactly anyway).
  int stiff_block_level = 0;
  core::Violation validate() const;
};

/// Result of an elastic solve.
struct ElasticSolution {
  /// kConverged when PCG met the tolerance and the true residual is within min(1e3 tol, sqrt(tol))
  /// (rounding allowance; PCG restarts up to twice to reach tol itself); kInfeasible on a breakdown.
  core::SolveStatus status = core::SolveStatus::kNotConverged;
  std::vector<double> displacement_mm;  ///< 3 * num_nodes, component fastest [mm]; 0 on eliminated dofs
  int iterations = 0;                   ///< PCG iterations
  double relative_residual = 0.0;       ///< true residual |f - K u| / |f| at return
  double setup_s = 0.0;                 ///< preconditioner set-up wall time [s]
  double solve_s = 0.0;                 ///< PCG wall time [s]
  std::size_t memory_bytes = 0;         ///< solver-owned memory (hierarchy, factor, work vectors) [bytes]
  int levels = 0;                       ///< multigrid levels including the fine one (1 for Jacobi)
  std::size_t free_dofs = 0;            ///< unknowns after elimination
  std::size_t stiff_block_dofs = 0;     ///< unknowns of the stiff-body block smoother (0: none)
};

/// Checks sizes and values of a problem (grid positive, arrays sized, E >= 0 finite, nu in [0, 0.5)).
/// Throws core::InputError naming the first offending array entry.
void validate_problem(const ElasticProblem& problem);

/// Matrix-free y = K u over the active elements, without any constraint applied.
/// u, returned y: 3 * num_nodes, component fastest [mm] -> [N]. threads: 0 = OpenMP default.
std::vector<double> apply_stiffness(const ElasticProblem& problem, const std::vector<double>& u,
                                    int threads = 0);

/// A linear map on vectors (out is resized by the callee as needed).
using LinearMap = std::function<void(const std::vector<double>& in, std::vector<double>& out)>;

/// Outcome of pcg().
struct PcgResult {
  core::SolveStatus status = core::SolveStatus::kNotConverged;
  int iterations = 0;
  double relative_residual = 0.0;  ///< recursive residual |r| / |b| at return
};

/// Preconditioned conjugate gradients for an SPD operator: iterates x (in: initial guess, out: solution)
/// until |b - A x| <= rtol |b|. Deterministic dot products for any thread count. A breakdown
/// (p^T A p <= 0, e.g. a singular operator) returns kInfeasible.
PcgResult pcg(const LinearMap& op, const LinearMap& preconditioner, const std::vector<double>& b,
              std::vector<double>& x, double rtol, int max_iterations, int threads = 0);

/// The solver for one problem. Construction builds the preconditioner (the multigrid hierarchy); the
/// problem is copied where needed, so it may be destroyed afterwards. Methods are const but share work
/// buffers: do not call them concurrently on one object.
class ElasticSolver {
 public:
  /// Validates problem and options (throws core::InputError) and builds the preconditioner.
  explicit ElasticSolver(const ElasticProblem& problem, SolverOptions options = {});
  ~ElasticSolver();
  ElasticSolver(ElasticSolver&&) noexcept;
  ElasticSolver& operator=(ElasticSolver&&) noexcept;

  /// Solves K u = f. initial_guess (3 * num_nodes) warm-starts PCG; eliminated dofs are ignored.
  ElasticSolution solve(const std::vector<double>* initial_guess = nullptr) const;

  /// The constrained operator: out = K in on free dofs, 0 on eliminated dofs (in's eliminated entries
  /// are treated as 0). Vectors 3 * num_nodes.
  void apply_operator(const std::vector<double>& in, std::vector<double>& out) const;
  /// One application of the preconditioner (a multigrid cycle, or Jacobi): out ~ K^-1 in on free dofs, 0 on
  /// eliminated dofs. Symmetric positive definite on the free dofs, so it also preconditions nearby
  /// SPD operators (e.g. K plus a positive coupling term) in pcg().
  void apply_preconditioner(const std::vector<double>& in, std::vector<double>& out) const;
  /// The same cycle, and `beside_coarse` (independent work, e.g. a block-diagonal partner's solve) runs on
  /// a thread of its own while the cycle is on its single-threaded coarse levels, so a second core does it
  /// there instead of competing with the multi-threaded fine level. Without such levels (one thread, no
  /// coarse level, Jacobi) it runs after the cycle. Same numbers either way.
  void apply_preconditioner(const std::vector<double>& in, std::vector<double>& out,
                            const std::function<void()>& beside_coarse) const;
  /// Per dof (3 * num_nodes): 1 = free unknown, 0 = eliminated.
  const std::vector<std::uint8_t>& free_dofs() const;
  /// Set-up wall time [s], levels, and memory owned by the solver [bytes].
  double setup_seconds() const;
  int levels() const;
  std::size_t memory_bytes() const;
  /// Unknowns of the fine-level stiff-body block (0 when there is none).
  std::size_t stiff_block_dofs() const;
  /// Diagnostics of the hierarchy (tests): the largest relative defect |A_c x - P^T A_f P x| / |P^T A_f P x|
  /// over the coarse levels for a pseudo-random x (are the stored coarse operators the Galerkin
  /// products?), and the most nodes of any coarse element (8, or more where stiffness classes meet).
  double galerkin_defect() const;
  int max_coarse_element_nodes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One-call convenience: ElasticSolver(problem, options).solve(initial_guess).
ElasticSolution solve_elastic(const ElasticProblem& problem, const SolverOptions& options = {},
                              const std::vector<double>* initial_guess = nullptr);

}  // namespace fgs::fem
