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
/// preconditioner diag(K^-1 approx, (S + dt H + D)^-1 approx), D_e = alpha_e^2 V_e / (lambda_e + 2 mu_e),
/// for large ones. The loop-coupled alternative, fixed-stress splitting, contracts by about
/// (alpha^2/K_dr) / (alpha^2/K_dr + 1/M) per sweep, which is 0.99996 for granulation tissue (K_dr 0.1 MPa,
/// M 2300 MPa): it does not converge in the soft-callus regime, so it is not used.
///
/// Known limitation (measured): in the soft-callus regime MINRES needs hundreds of iterations, because the
/// local Schur term D_e overestimates the pressure Schur complement by up to (lambda + 2 mu)_soft / K for
/// pressure modes confined by stiff struts (~1e-4). On a 0.25 M-unknown plated defect (granulation
/// tissue) 300 iterations per step reach a relative residual of only 4e-4 .. 8e-5. Large solves therefore
/// return kNotConverged at tight tolerances; a multilevel pressure Schur approximation is the next step.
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
  kMultigrid,  ///< one V-cycle of the elastic solver's geometric multigrid (elastic_solver.hpp)
  kJacobi,     ///< diagonal scaling (for comparison; poor at high stiffness contrast)
};

/// Options of the poroelastic solve; validate() throws core::InputError naming the bad field.
struct PoroelasticOptions {
  double relative_tolerance = 1e-8;      ///< MINRES: preconditioned residual / preconditioned rhs
  int max_iterations = 2000;             ///< MINRES iterations per time step
  FluidVelocity velocity = FluidVelocity::kDarcyFlux;
  ShearStrainDefinition strain = ShearStrainDefinition::kTensor;  ///< octahedral shear variant (fields.hpp)
  PoroLinearSolver linear_solver = PoroLinearSolver::kAuto;
  std::size_t direct_max_dofs = 20000;   ///< kAuto switches to MINRES above this many unknowns
  PoroMechanicsPreconditioner mechanics = PoroMechanicsPreconditioner::kMultigrid;
  /// MINRES preconditioner only (iterations, not the solution): 0 uses the drained stiffness in the
  /// displacement block; a value in (0, 0.5) stiffens fluid elements towards their undrained bulk modulus
  /// lambda + alpha^2 V / A_ee, capped at this Poisson's ratio, with the pressure block's Schur term
  /// alpha^2 V / (lambda' + 2 mu) following the stiffened lambda'.
  /// Default 0.45: on the test problems it cut MINRES iterations by 1.3-2x against 0 (drained block).
  double preconditioner_max_poisson = 0.45;
  /// Throws core::InputError("PoroelasticOptions", field, value, rule) on a bad value.
  void validate() const;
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

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fgs::fem
