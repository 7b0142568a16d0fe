#include "cli/fe_resolution.hpp"

#include <cmath>

#include "core/error.hpp"
#include "io/strict_toml.hpp"

namespace fgs::cli {

int fe_factor_for(const defect::DefectSpec& spec, double element_mm, const std::string& option) {
  if (element_mm == 0) return spec.mesh.fe_factor;
  const double ratio = element_mm / spec.mesh.lattice_mm;
  const int k = int(std::lround(ratio));
  if (!(element_mm > 0) || k < 1 || std::abs(ratio - k) > 1e-6 || spec.mesh.grid_multiple % k != 0)
    throw core::InputError("", option, io::format_number(element_mm),
                           "must be lattice_mm (" + io::format_number(spec.mesh.lattice_mm) +
                               ") times a divisor of mesh.grid_multiple (" +
                               std::to_string(spec.mesh.grid_multiple) + ")");
  return k;
}

}  // namespace fgs::cli
