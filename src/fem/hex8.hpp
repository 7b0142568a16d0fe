#pragma once
/// The trilinear hexahedron (hex8) on a cube of edge h [mm], the only element of the voxel FE model.
///
/// Local node order: node a = i + 2*j + 4*k for the corner offsets (i, j, k) in {0,1}^3 (i fastest),
/// the same order as the global node numbering of problem.hpp, so global node of local node a of element
/// (ex,ey,ez) is node_index(grid, ex+i, ey+j, ez+k). Local dof 3*a + c is component c (x, y, z) of node a.
/// Reference coordinates xi are in [0,1]^3 (xi = (x - corner)/h). Voigt order for strain and stress is
/// (xx, yy, zz, yz, xz, xy) with engineering shear strains (gamma = 2 eps).
/// Integration: 2x2x2 Gauss (exact for every matrix here on an undistorted cube).
#include <array>

#include <Eigen/Dense>

namespace fgs::fem::hex8 {

inline constexpr int kNodes = 8;   ///< nodes per element
inline constexpr int kDofs = 24;   ///< displacement dofs per element (3 per node)
inline constexpr int kGauss = 8;   ///< Gauss points per element

using Matrix24 = Eigen::Matrix<double, 24, 24>;   ///< element matrix over the 24 displacement dofs
using Vector24 = Eigen::Matrix<double, 24, 1>;    ///< element displacement / force vector
using Matrix8 = Eigen::Matrix<double, 8, 8>;      ///< scalar (one dof per node) element matrix
using Vector8 = Eigen::Matrix<double, 8, 1>;      ///< scalar nodal values of one element
using Matrix24x8 = Eigen::Matrix<double, 24, 8>;  ///< displacement dofs x scalar nodes
using Gradients = Eigen::Matrix<double, 3, 8>;    ///< column a = grad N_a [1/mm]
using BMatrix = Eigen::Matrix<double, 6, 24>;     ///< strain-displacement, Voigt rows [1/mm]
using Matrix6 = Eigen::Matrix<double, 6, 6>;      ///< Voigt elasticity matrix [MPa]

/// Corner offset (i, j, k) of local node a.
constexpr std::array<int, 3> corner(int a) { return {a & 1, (a >> 1) & 1, (a >> 2) & 1}; }

/// Reference coordinates in [0,1]^3 of Gauss point g (0..7, same bit order as the nodes).
std::array<double, 3> gauss_point(int g);
/// Gauss weight in reference coordinates (1/8 each; multiply by h^3 for a physical volume).
inline constexpr double kGaussWeight = 0.125;
/// Reference coordinates of the element centre.
inline constexpr std::array<double, 3> kCentre{0.5, 0.5, 0.5};

/// Shape functions N_a at reference point xi (dimensionless; sum to 1).
Vector8 shape_values(const std::array<double, 3>& xi);
/// Physical gradients dN_a/dx_c [1/mm] at reference point xi for edge h [mm]; 3 x 8.
Gradients gradients(const std::array<double, 3>& xi, double h);
/// Physical gradients at the element centre [1/mm]; 3 x 8.
Gradients centre_gradients(double h);
/// Strain-displacement matrix B (6 x 24, Voigt rows, engineering shear) from 3 x 8 gradients [1/mm].
BMatrix strain_displacement(const Gradients& grad);

/// Lame's first parameter lambda = E nu / ((1+nu)(1-2nu)) [MPa].
inline double lame_lambda(double youngs_MPa, double poisson) {
  return youngs_MPa * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson));
}
/// Shear modulus mu = E / (2(1+nu)) [MPa].
inline double lame_mu(double youngs_MPa, double poisson) { return youngs_MPa / (2.0 * (1.0 + poisson)); }
/// Isotropic Voigt elasticity matrix D [MPa] (engineering shear strains).
Matrix6 elasticity_matrix(double youngs_MPa, double poisson);

/// Stiffness split Ke = h * (lambda * unit_lambda_stiffness() + mu * unit_mu_stiffness()), where the unit
/// matrices are integrals over the unit cube: K_lambda = int B^T m m^T B, K_mu = int B^T diag(2,2,2,1,1,1) B.
/// Both are symmetric positive semi-definite and vanish on the 6 rigid-body modes. Dimensionless.
const Matrix24& unit_lambda_stiffness();
const Matrix24& unit_mu_stiffness();
/// Element stiffness Ke [N/mm] (24 x 24) of a cube of edge h [mm]; Ke scales as E*h.
Matrix24 stiffness(double youngs_MPa, double poisson, double h);

/// Divergence vector q_(3a+c) = int dN_a/dx_c dV [mm^2] (24): the coupling to an element-constant
/// pressure, f = -q p gives the nodal forces [N] of a pore pressure p [MPa]; q . u_e = volume change [mm^3].
Vector24 divergence_vector(double h);
/// Coupling matrix Q_(3a+c),b = int dN_a/dx_c N_b dV [mm^2] (24 x 8) to a trilinear nodal pressure
/// (the Biot term: f = -alpha Q p; Q^T u_e = nodal volume change). Column sums equal divergence_vector.
Matrix24x8 coupling_matrix(double h);
/// Scalar Laplacian L_ab = int grad N_a . grad N_b dV [mm] (8 x 8); multiply by a permeability.
Matrix8 laplacian(double h);
/// Consistent scalar mass M_ab = int N_a N_b dV [mm^3] (8 x 8); multiply by a storage coefficient.
Matrix8 mass(double h);

}  // namespace fgs::fem::hex8
