#pragma once
/// Biot poroelasticity on the voxel grid (u–p formulation).
///
/// Discretisation: trilinear hexahedra for the displacement u (3 dofs per node) and an element-constant
/// pore pressure p (one dof per element, Q1–P0). The fluid flux between face-neighbouring elements uses a
/// two-point flux with the harmonic mean of the neighbours' k/mu; a drained face (all four nodes drained,
/// no fluid neighbour) holds p = 0 half an element away. Why P0: the outputs the regeneration model needs
/// are per element, the two-point flux is monotone (no negative pressures at a drained face), the pressure
/// coupling is then exactly the volumetric term of the selectively reduced-integrated hex (no volumetric
/// locking in the nearly undrained soft callus). Q1–P0 is not uniformly inf-sup stable (a checkerboard
/// pressure mode exists for fully enclosed incompressible regions); none was seen in the benchmarks, and a
/// face-jump stabilisation tried here cost 6 % in the Terzaghi settlement, so none is applied.
///
/// Equations (effective stress sigma = D eps - alpha p I):
///   momentum:  K u - G p = f(t)
///   mass:      G^T (u - u_old) + S (p - p_old) + dt H p = 0      (backward Euler)
/// with G_{dof,e} = alpha_e * integral over e of div(N_dof), S = diag(V_e / M_e), H the two-point flux
/// matrix. The symmetric system [K, -G; -G^T, -(S + dt H)] is solved as a whole
/// (monolithic): by a sparse LDL^T factorisation for small models, or by MINRES with the block-diagonal
/// preconditioner diag(K'^-1 approx, P^-1) for large ones, where K' is the displacement block stiffened
/// towards the undrained response (preconditioner_max_poisson) and P approximates the pressure Schur
/// complement A + G^T K^-1 G (A = S + dt H). The loop-coupled alternative, fixed-stress splitting,
/// contracts by about (alpha^2/K_dr) / (alpha^2/K_dr + 1/M) per sweep, which is 0.99996 for granulation
/// tissue (K_dr 0.1 MPa, M 2300 MPa): it does not converge in the soft-callus regime, so it is not used.
///
/// Pressure Schur approximation (schur). The local term D_e = alpha_e^2 V_e / (lambda_e + 2 mu_e) (kLocal)
/// overestimates the Schur complement for pressure modes confined by stiff struts (a soft element
/// cannot change volume when its nodes are tied to titanium) by up to (lambda + 2 mu)_soft / K_Ti: on the
/// plated defect MINRES then needs ~700 iterations per step. The default kSparse uses the SIMPLE-type
/// matrix P = A + c G^T diag(K')^-1 G (a 27-point P0 stencil; a node tied to a strut has a huge K'
/// diagonal, so confinement is captured), factored exactly by CHOLMOD once per dt. Measured on the day-6
/// axial Type 2 defect model at 1 mm (0.15 M unknowns, 31 k pressure dofs, factor 6.8 M entries, same
/// run, V-cycle block): 418 iterations to 1e-10 against 1993 for kLocal to 1e-8; each iteration costs
/// ~2x kLocal's (the triangular solves), so the update is 2-3x faster at equal tolerance. With the
/// default W-cycle and tolerance 1e-4: 83 iterations, 12.4 s against 121.5 s for the former default
/// (kLocal, V-cycle, 1e-8) in one run on a loaded 2-core machine (load average 6-8). An incomplete Cholesky of
/// the same matrix (kSparseIncomplete) needs 2.6x more iterations than the exact factor.
/// Large pressure counts (above sparse_schur_max_pressure_dofs) fall back to kJacobiDiagonal, the
/// diagonal of the same matrix with an incomplete Cholesky (2x fewer iterations than kLocal).
///
/// Tolerance: MINRES stops on the preconditioned residual. With kSparse it tracks the stimulus error
/// S = gamma/0.0375 + v/0.003 on that model (against a 1e-10 solution): 1e-3 / 1e-4 / 1e-5 / 1e-6 give a
/// largest |dS| over pore elements of 6.5e-3 / 8.6e-4 / 7.3e-5 / 6.7e-6 and phenotype band fractions within
/// 0.04 / 0.04 / 0.00 / 0.00 percentage points; with kLocal 1e-4 is off by 2.4e-2 in S and 0.35 points.
/// The default 1e-4 keeps a factor 10 of margin on the band fractions.
///
/// Expected element data (filled by the defect / evaluate modules from the constituents):
///   Biot coefficient    alpha = 1 - K_drained / K_grain,            K_drained = E / (3 (1 - 2 nu))
///   storage             1/M   = n / K_fluid + (alpha - n) / K_grain, n = porosity
///   permeability        k/mu in mm^4/(N s) (1e-14 m^4/(N s) = 1e-2 mm^4/(N s))
/// An element with alpha = 0, 1/M = 0 and k = 0 (pure titanium, steel) carries no pressure unknown.
#include <cstddef>
#include <memory>
#include <vector>

#include "core/error.hpp"
#include "core/violation.hpp"
#include "fem/elastic_solver.hpp"
#include "fem/fields.hpp"
#include "fem/problem.hpp"

namespace fgs::fem {

/// Which fluid velocity is reported per element.
enum class FluidVelocity {
  kDarcyFlux,  ///< q = -(k/mu) grad p [mm/s]
  kSeepage,    ///< q / porosity [mm/s] (porosity 0 reports 0)
};

/// Linear solver for each backward-Euler step.
enum class PoroLinearSolver {
  kAuto,     ///< direct up to `direct_max_dofs` unknowns, MINRES above
  kDirect,   ///< sparse LDL^T of the whole symmetric quasi-definite system
  kMinres,   ///< block-preconditioned MINRES (matrix-free displacement operator)
};

/// Approximate inverse of the displacement block inside the MINRES preconditioner.
enum class PoroMechanicsPreconditioner {
  kMultigrid,  ///< one cycle of the elastic solver's geometric multigrid (elastic_solver.hpp; W by default)
  kJacobi,     ///< diagonal scaling (for comparison; poor at high stiffness contrast)
};

/// Approximation of the pressure Schur complement A + G^T K^-1 G (A = S + dt H) inside the MINRES
/// preconditioner; its inverse is applied by a factorisation of the sparse matrix named here.
enum class PoroSchurApproximation {
  kLocal,        ///< A + diag(alpha^2 V / (lambda' + 2 mu)), incomplete Cholesky (overestimates confined modes)
  kJacobiDiagonal,  ///< A + diag(G^T diag(K')^-1 G), incomplete Cholesky: a node tied to a stiff strut has
                    ///< a huge K' diagonal, so a confined element's term is small
  kSparse,       ///< A + G^T diag(K')^-1 G (27-point P0 stencil), sparse Cholesky (CHOLMOD) once per dt
  kSparseIncomplete,  ///< the same matrix, incomplete Cholesky (cheaper to apply, more iterations)
};

/// Time discretisation of the mass balance in each step.
enum class PoroTimeScheme {
  kBackwardEuler,  ///< first order: (m - m_old) / dt + H p = 0, with m = G^T u + S p the fluid content
  /// Second order: the variable-step BDF2 formula over the last two steps, a backward-Euler step
  /// where there is no earlier step or the step is more than 1 + sqrt(2) times the one before (the
  /// formula's zero-stability bound). Its matrix is backward Euler's with dt scaled by
  /// (1 + w) / (1 + 2 w), w = dt / previous dt. PoroelasticSequence grades the ramp's steps
  /// (ramp_step_ends) so that every step has the first one's matrix: the same cost as backward Euler.
  kBdf2,
};

/// "euler" or "bdf2" (the names the command line and run manifests use).
const char* to_string(PoroTimeScheme scheme);

/// Options of the poroelastic solve; validate() returns the first rule broken.
struct PoroelasticOptions {
  double relative_tolerance = 1e-4;      ///< MINRES: preconditioned residual / preconditioned rhs (see above)
  int max_iterations = 2000;             ///< MINRES iterations per time step
  FluidVelocity velocity = FluidVelocity::kDarcyFlux;
  ShearStrainDefinition strain = ShearStrainDefinition::kTensor;  ///< octahedral shear variant (fields.hpp)
  PoroLinearSolver linear_solver = PoroLinearSolver::kAuto;
  std::size_t direct_max_dofs = 20000;   ///< kAuto switches to MINRES above this many unknowns
  PoroMechanicsPreconditioner mechanics = PoroMechanicsPreconditioner::kMultigrid;
  /// Hierarchy and cycle of the kMultigrid displacement block (its tolerance and iteration limit are
  /// unused). Default W-cycle: on the day-6 defect model 83 iterations against 103 (V) at 1e-4, 14 % less wall.
  /// The coarsest level is solved exactly up to 10 000 dofs (one level fewer on the 1 mm defect model than
  /// the elastic default's 3 000) and the Chebyshev smoother aims at [lmax/10, 1.1 lmax] (elastic default
  /// 20): with the stronger coarse correction the smoother need only damp the top of the spectrum. On the
  /// 19 recorded updates of a 60-day run (bench_poro_updates --replay, variant coarse:10000+range:10):
  /// axial Type 2 1005 -> 842 MINRES iterations, 22.5 -> 19.4 s; radial Type 1 908 -> 744, 23.7 -> 19.7 s
  /// (bench/evaluate/README.md).
  SolverOptions multigrid = [] {
    SolverOptions o;
    o.cycle = Cycle::kW;
    o.coarse_max_dofs = 10000;
    o.smoother_range = 10.0;
    return o;
  }();
  /// MINRES preconditioner only (iterations, not the solution): 0 uses the drained stiffness in the
  /// displacement block; a value in (0, 0.5) stiffens fluid elements towards their undrained bulk modulus
  /// lambda + alpha^2 V / A_ee, capped at this Poisson's ratio, with the pressure block's Schur term
  /// alpha^2 V / (lambda' + 2 mu) following the stiffened lambda'.
  /// Default 0.45: on the test problems it cut MINRES iterations by 1.3-2x against 0 (drained block).
  double preconditioner_max_poisson = 0.45;
  PoroSchurApproximation schur = PoroSchurApproximation::kSparse;  ///< MINRES pressure block
  /// kSparse above this many pressure unknowns falls back to kJacobiDiagonal (factor memory and time).
  std::size_t sparse_schur_max_pressure_dofs = 200000;
  /// kSparse / kSparseIncomplete: c in A + c G^T diag(K')^-1 G, > 0. diag(K')^-1 underestimates K'^-1
  /// for smooth modes; on the day-6 defect model c = 4 cut iterations by 1.2x against c = 1 (2 and 8 less).
  double schur_scale = 4.0;
  /// MINRES with the multigrid block on more than one OpenMP thread: the pressure block's solve runs on
  /// a thread of its own while the multigrid cycle is on its coarse levels, which use one thread
  /// (ElasticSolver::apply_preconditioner). The numbers are the same either way.
  bool overlap_pressure_solve = true;
  /// Backward Euler here (any load history); the regeneration loop's ramp uses BDF2
  /// (evaluate::RegenerationOptions::poro).
  PoroTimeScheme time_scheme = PoroTimeScheme::kBackwardEuler;
  /// The first rule broken, if any (keys: the member names, "multigrid.<name>").
  core::Violation validate() const;
};

/// Result of a ramped poroelastic solve; fields at the end of the ramp (t = ramp_time_s).
struct PoroelasticSolution {
  core::SolveStatus status = core::SolveStatus::kNotConverged;
  std::vector<double> displacement_mm;        ///< 3 per node, component fastest [mm]
  std::vector<double> pressure_MPa;           ///< per element (the P0 unknown), 0 where no fluid [MPa]
  std::vector<float> octahedral_shear_strain; ///< per element [-], 0 for void elements
  std::vector<float> fluid_velocity_mm_per_s; ///< per element, |Darcy flux| or |seepage velocity| [mm/s]
  std::vector<float> pore_pressure_MPa;       ///< per element [MPa]
  std::vector<float> von_mises_MPa;           ///< per element, of the effective stress D eps [MPa]
                                              ///< (equal to the total stress's: p is hydrostatic)
  int iterations = 0;                         ///< MINRES iterations summed over the time steps (0: direct)
  double relative_residual = 0.0;             ///< worst over the steps (preconditioned norm for MINRES)
  double wall_s = 0.0;                        ///< wall time of the solve [s]
};

/// Solves the problem with the load ramped linearly from 0 to problem.solid.force_N over
/// problem.ramp_time_s in problem.time_steps backward-Euler steps, starting from rest (u = 0, p = 0).
/// `warm_start` (a previous solution of a similar problem, same grid) seeds each step's iterative solve
/// with the previous end state scaled by t / ramp_time_s. Returns kInfeasible for inconsistent arrays.
PoroelasticSolution solve_poroelastic(const PoroelasticProblem& problem, const PoroelasticOptions& options,
                                      const PoroelasticSolution* warm_start = nullptr);

/// Initial guess of each backward-Euler step in PoroelasticSequence::solve.
enum class PoroGuess {
  kScaledLast,    ///< the previous problem's end state scaled by t / ramp_time_s (solve_poroelastic's warm start)
  kSameStep,      ///< the previous problem's state after the same step
  kExtrapolated,  ///< 2 x (previous problem's state after the step) - (the one before's), linear over problems
};

/// What a PoroelasticSequence carries from one problem to the next.
struct PoroelasticReuse {
  /// Keep the pressure factor's symbolic analysis (CHOLMOD ordering and supernodes) while the pressure
  /// matrix's pattern is unchanged. The numbers are the same as with a fresh analysis.
  bool symbolic = true;
  /// Keep the whole MINRES preconditioner (stiffened multigrid hierarchy and pressure factor) of an
  /// earlier problem, rebuilding it for the problem after one whose MINRES iterations exceed
  /// (1 + rebuild_growth) times those of the problem it was built for. The preconditioner only steers
  /// MINRES, which still meets the tolerance, but the iterates and so the last digits change.
  bool numeric = false;
  double rebuild_growth = 0.25;  ///< >= 0
  PoroGuess guess = PoroGuess::kScaledLast;
  /// The first rule broken, if any.
  core::Violation validate() const;
};

/// Ends of the ramp's time steps as fractions of the ramp, 0 first and 1 last (steps + 1 values):
/// equal steps for backward Euler; for BDF2 steps graded so that all share one matrix (the first,
/// backward-Euler step is the shortest, 0.38 of the ramp at 2 steps).
std::vector<double> ramp_step_ends(int steps, PoroTimeScheme scheme);

/// Counters of a PoroelasticSequence (tests, benchmarks).
struct PoroelasticSequenceStats {
  int solves = 0;
  int preconditioner_builds = 0;  ///< numeric builds of the MINRES preconditioner (one per step length per problem without reuse)
  int symbolic_analyses = 0;      ///< CHOLMOD analyses of the pressure block
};

/// Solves a sequence of problems on one grid whose properties change slowly (the regeneration loop's FE
/// updates), each like solve_poroelastic, warm-started from the previous solution and reusing what
/// PoroelasticReuse allows. Not for concurrent use.
class PoroelasticSequence {
 public:
  /// Throws core::InputError on bad options.
  explicit PoroelasticSequence(const PoroelasticOptions& options, const PoroelasticReuse& reuse = {});
  ~PoroelasticSequence();
  PoroelasticSequence(const PoroelasticSequence&) = delete;
  PoroelasticSequence& operator=(const PoroelasticSequence&) = delete;

  /// Solves `problem`; a problem on another grid than the previous one starts afresh (no warm start,
  /// no reuse). Results as solve_poroelastic(problem, options, previous solution) when `reuse` is the
  /// default.
  PoroelasticSolution solve(const PoroelasticProblem& problem);
  /// Replaces what the next solve starts from by `solution` (a previous solution on the same grid,
  /// e.g. restored from a checkpoint), as solve_poroelastic's warm_start; drops the reused preconditioner.
  void set_warm_start(const PoroelasticSolution& solution);
  PoroelasticSequenceStats stats() const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

/// Lower-level time stepper for arbitrary load histories (consolidation benchmarks, holds after a ramp).
/// State starts at rest. Each step solves for time t + dt under load_factor * problem.solid.force_N.
class PoroelasticStepper {
 public:
  /// `ties`: optional groups of displacement dofs (3*node + component) constrained to move together
  /// (a rigid frictionless platen); every member must be free. Throws core::InputError on bad options
  /// or inconsistent array sizes.
  PoroelasticStepper(const PoroelasticProblem& problem, const PoroelasticOptions& options,
                     const std::vector<std::vector<std::size_t>>& ties = {});
  ~PoroelasticStepper();
  PoroelasticStepper(const PoroelasticStepper&) = delete;
  PoroelasticStepper& operator=(const PoroelasticStepper&) = delete;

  /// One backward-Euler step of length dt [s] > 0 to load factor `load_factor`. `guess` (optional):
  /// full-size displacement (3 per node) and pressure (per element) to start the iterative solve from;
  /// without it the previous state is used.
  core::SolveStatus step(double load_factor, double dt_s, const std::vector<double>* guess_u = nullptr,
                         const std::vector<double>* guess_p = nullptr);
  /// Current displacement, 3 per node [mm].
  const std::vector<double>& displacement() const;
  /// Current pressure, per element [MPa] (0 where there is no fluid unknown).
  const std::vector<double>& pressure() const;
  /// Per-element fields of the current state: strain, fluid velocity, pressure, von Mises.
  void fill_fields(PoroelasticSolution& out) const;
  /// Iterations of the last step (0 for the direct solver) and its relative residual.
  int last_iterations() const;
  double last_relative_residual() const;
  /// Unknowns of the coupled system (free displacement dofs + pressure dofs).
  std::size_t num_unknowns() const;

  /// A sparse symmetric matrix's lower triangle in compressed columns (tests).
  struct LowerTriangle {
    std::vector<int> outer, inner;
    std::vector<double> value;
  };
  /// The kSparse pressure block A + c G^T diag(K)^-1 G for step length dt, with the drained stiffness
  /// diagonal K, as the preconditioner assembles it from the element stencils, or (`general_product`)
  /// by Eigen's general sparse product and sum: the reference the stencil assembly must match to the bit.
  LowerTriangle sparse_schur_matrix(double dt, bool general_product) const;

 private:
  friend class PoroelasticSequence;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fgs::fem
