#include "cli/fe_resolution.hpp"

#include "core/error.hpp"
#include "io/strict_toml.hpp"

namespace fgs::cli {

int fe_factor_for(const defect::DefectSpec& spec, double element_mm, const std::string& option) {
  if (element_mm == 0) return spec.mesh.fe_factor;
  const defect::ElementFactor f = defect::element_factor(spec, element_mm);
  if (f.sites == 0) throw core::InputError("", option, io::format_number(element_mm), f.rule);
  return f.sites;
}

}  // namespace fgs::cli
