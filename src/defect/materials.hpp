#pragma once
/// Element properties from lattice sites by the rule of mixtures: each FE element holds k^3 sites of the
/// 0.1 mm lattice, and its properties are block averages of the sites' material properties.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "core/grid.hpp"
#include "defect/defect_spec.hpp"

namespace fgs::defect {

/// Per-element properties on an element grid (every array has grid.size() entries, x fastest), in the
/// units of fem/problem.hpp.
struct ElementProperties {
  core::Grid3 grid;                            ///< element grid (lattice coarsened by the factor)
  std::vector<float> youngs_MPa;               ///< mean over all k^3 sites (void counts as 0)
  std::vector<float> poisson;                  ///< mean over the non-void sites
  std::vector<float> permeability_mm4_per_Ns;  ///< mean over the non-void sites
  std::vector<float> porosity;                 ///< mean over the non-void sites
  std::vector<float> biot_alpha;               ///< mean of the sites' alpha over the non-void sites
  std::vector<float> storage_per_MPa;          ///< mean of the sites' 1/M over the non-void sites
  std::vector<float> filled_fraction;          ///< non-void sites / k^3
};

/// The seven per-element arrays of `p` in one fixed order, as pointers (const when `p` is const): one
/// list for the code that averages, compares or serialises property sets field by field.
template <class Props>
auto property_arrays(Props& p) {
  return std::array{&p.youngs_MPa, &p.poisson,    &p.permeability_mm4_per_Ns, &p.porosity,
                    &p.biot_alpha, &p.storage_per_MPa, &p.filled_fraction};
}

/// Biot coefficient of a site: alpha = 1 - K_drained / K_grain with K_drained = E / (3 (1 - 2 nu)),
/// clamped to [0, 1] (cortical bone of Table 1 has K_drained > K_grain, i.e. alpha = 0). 0 for a
/// material without fluid phase (porosity 0).
double biot_alpha(const SiteMaterial& m);
/// Storage coefficient 1/M = n / K_fluid + (alpha - n) / K_grain [1/MPa], clamped at 0; 0 without
/// fluid phase.
double storage_per_MPa(const SiteMaterial& m);

/// Block average of per-site materials over factor^3 sites per element. `material_id` has
/// lattice.size() entries (x fastest), each an index into `table`; a table entry with youngs_MPa == 0
/// is void. lattice.nx, ny, nz must be divisible by `factor` (throws std::invalid_argument otherwise,
/// or if an id is outside the table).
ElementProperties block_average(const core::Grid3& lattice, std::span<const std::uint8_t> material_id,
                                std::span<const SiteMaterial> table, int factor);

/// The day-0 material of each core::Label value (table index = label value, 8 entries): callus and
/// pores granulation tissue, cortical bone, marrow, scaffold titanium, plate and screws steel, void empty.
std::vector<SiteMaterial> label_materials(const Materials& materials);

/// Fraction of the factor^3 sites of each element that carry `label` (element grid = lattice coarsened
/// by factor; same divisibility rule as block_average).
std::vector<float> label_fraction(const core::Grid3& lattice, std::span<const std::uint8_t> labels,
                                  int factor, std::uint8_t label);

}  // namespace fgs::defect
