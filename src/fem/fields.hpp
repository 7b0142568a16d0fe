#pragma once
/// Per-element recovery of stress and strain measures at the element centre from a nodal displacement.
#include <array>
#include <vector>

#include "fem/problem.hpp"

namespace fgs::fem {

/// How shear strains enter the octahedral shear strain.
/// kTensor: gamma_oct = (2/3) sqrt((e_xx-e_yy)^2 + (e_yy-e_zz)^2 + (e_zz-e_xx)^2
///                                 + 6 (e_xy^2 + e_yz^2 + e_zx^2)) with tensor shears e_ij = gamma_ij / 2,
///   equal to (2/3) sqrt((e1-e2)^2 + (e2-e3)^2 + (e3-e1)^2) in principal strains (the textbook form).
/// kEngineering: the same expression with the engineering shears gamma_ij in place of e_ij (the form of
///   the public mechanobiology code, mechanobiology.md section 2); it weighs shear 4x more under the root.
enum class ShearStrainDefinition { kTensor, kEngineering };

/// Per-element fields, grid.size() entries each (x fastest); 0 for void elements (youngs_MPa == 0).
struct ElementFields {
  std::vector<float> von_mises_MPa;            ///< von Mises stress of sigma = D eps [MPa]
  std::vector<float> octahedral_shear_strain;  ///< gamma_oct per the chosen definition [-]
  std::vector<float> volumetric_strain;        ///< trace of the strain tensor [-]
};

/// Strain at the element centre (Voigt xx, yy, zz, yz, xz, xy; engineering shears) of element (i,j,k).
/// u: 3 * num_nodes [mm].
std::array<double, 6> element_centre_strain(const ElasticProblem& problem, const std::vector<double>& u, int i,
                                            int j, int k);

/// Von Mises stress [MPa] of a Voigt stress (xx, yy, zz, yz, xz, xy).
double von_mises(const std::array<double, 6>& stress_MPa);
/// Octahedral shear strain of a Voigt strain (engineering shears) under the given definition.
double octahedral_shear_strain(const std::array<double, 6>& strain, ShearStrainDefinition definition);

/// Recovers the fields of every element at its centre. u: 3 * num_nodes [mm]. Throws
/// std::invalid_argument if u has the wrong size.
ElementFields element_fields(const ElasticProblem& problem, const std::vector<double>& u,
                             ShearStrainDefinition definition = ShearStrainDefinition::kTensor);

}  // namespace fgs::fem
