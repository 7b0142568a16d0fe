#pragma once
/// The FE element size asked for on the command line, as a factor of the defect's lattice.
#include <string>

#include "defect/defect_spec.hpp"

namespace fgs::cli {

/// --element-mm (0: the defect file's mesh.fe_factor) as the number of lattice sites per element edge;
/// it must be lattice_mm times a divisor of mesh.grid_multiple. Throws core::InputError naming `option`.
int fe_factor_for(const defect::DefectSpec& spec, double element_mm, const std::string& option = "--element-mm");

}  // namespace fgs::cli
