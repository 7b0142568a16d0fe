#include "defect/materials.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace fgs::defect {

namespace {
void check_factor(const core::Grid3& lattice, std::size_t sites, int factor, const char* who) {
  if (factor < 1 || lattice.nx % factor || lattice.ny % factor || lattice.nz % factor)
    throw std::invalid_argument(std::string(who) + ": lattice dimensions must be divisible by the factor " +
                                std::to_string(factor));
  if (sites != lattice.size())
    throw std::invalid_argument(std::string(who) + ": one entry per lattice site expected");
}

/// Calls body(element index, site index) over every site, element by element in lattice order.
template <class Body>
void for_each_site(const core::Grid3& lattice, int f, Body&& body) {
  const int nxe = lattice.nx / f, nye = lattice.ny / f;
  for (int k = 0; k < lattice.nz; ++k) {
    const std::size_t ek = std::size_t(k / f) * nye;
    for (int j = 0; j < lattice.ny; ++j) {
      const std::size_t ej = (ek + std::size_t(j / f)) * nxe;
      const std::size_t row = lattice.index(0, j, k);
      for (int i = 0; i < lattice.nx; ++i) body(ej + std::size_t(i / f), row + std::size_t(i));
    }
  }
}
}  // namespace

double biot_alpha(const SiteMaterial& m) {
  if (m.porosity <= 0.0 || m.grain_bulk_MPa <= 0.0) return 0.0;
  const double k_drained = m.youngs_MPa / (3.0 * (1.0 - 2.0 * m.poisson));
  return std::clamp(1.0 - k_drained / m.grain_bulk_MPa, 0.0, 1.0);
}

double storage_per_MPa(const SiteMaterial& m) {
  if (m.porosity <= 0.0 || m.grain_bulk_MPa <= 0.0 || m.fluid_bulk_MPa <= 0.0) return 0.0;
  const double a = biot_alpha(m);
  return std::max(0.0, m.porosity / m.fluid_bulk_MPa + (a - m.porosity) / m.grain_bulk_MPa);
}

ElementProperties block_average(const core::Grid3& lattice, std::span<const std::uint8_t> material_id,
                                std::span<const SiteMaterial> table, int factor) {
  check_factor(lattice, material_id.size(), factor, "block_average");
  struct Derived {
    double e, nu, k, n, alpha, storage;
    bool filled;
  };
  std::vector<Derived> derived;
  for (const SiteMaterial& m : table)
    derived.push_back({m.youngs_MPa, m.poisson, m.permeability_mm4_per_Ns, m.porosity, biot_alpha(m),
                       storage_per_MPa(m), m.youngs_MPa > 0.0});
  ElementProperties out;
  out.grid = lattice.coarsened(factor);
  const core::Grid3& eg = out.grid;
  const std::size_t ne = eg.size();
  out.youngs_MPa.resize(ne);
  out.poisson.resize(ne);
  out.permeability_mm4_per_Ns.resize(ne);
  out.porosity.resize(ne);
  out.biot_alpha.resize(ne);
  out.storage_per_MPa.resize(ne);
  out.filled_fraction.resize(ne);
  const double sites = double(factor) * factor * factor;
  // One layer of elements at a time (layers in parallel, each summed in the same site order whatever
  // the thread count): sums of 6 properties and the filled count per element.
  const std::size_t layer = std::size_t(eg.nx) * std::size_t(eg.ny);
  int bad_id = -1;
#pragma omp parallel
  {
    std::vector<double> sum(layer * 6);
    std::vector<std::uint32_t> filled(layer);
#pragma omp for schedule(static)
    for (int ke = 0; ke < eg.nz; ++ke) {
      std::fill(sum.begin(), sum.end(), 0.0);
      std::fill(filled.begin(), filled.end(), 0u);
      for (int k = ke * factor; k < (ke + 1) * factor; ++k)
        for (int j = 0; j < lattice.ny; ++j) {
          const std::size_t erow = std::size_t(j / factor) * std::size_t(eg.nx);
          const std::uint8_t* ids = material_id.data() + lattice.index(0, j, k);
          for (int i = 0; i < lattice.nx; ++i) {
            const std::uint8_t id = ids[i];
            if (id >= derived.size()) {
#pragma omp critical(block_average_bad_id)
              bad_id = std::max(bad_id, int(id));  // the largest: the same one for any thread count
              continue;
            }
            const Derived& d = derived[id];
            if (!d.filled) continue;
            const std::size_t e = erow + std::size_t(i / factor);
            double* a = &sum[6 * e];
            a[0] += d.e;
            a[1] += d.nu;
            a[2] += d.k;
            a[3] += d.n;
            a[4] += d.alpha;
            a[5] += d.storage;
            ++filled[e];
          }
        }
      for (std::size_t q = 0; q < layer; ++q) {
        const std::size_t e = std::size_t(ke) * layer + q;
        const double* a = &sum[6 * q];
        const double c = filled[q];
        out.youngs_MPa[e] = float(a[0] / sites);
        out.filled_fraction[e] = float(c / sites);
        if (c == 0) {
          out.poisson[e] = 0.0f;
          out.permeability_mm4_per_Ns[e] = out.porosity[e] = out.biot_alpha[e] = out.storage_per_MPa[e] = 0.0f;
          continue;
        }
        out.poisson[e] = float(a[1] / c);
        out.permeability_mm4_per_Ns[e] = float(a[2] / c);
        out.porosity[e] = float(a[3] / c);
        out.biot_alpha[e] = float(a[4] / c);
        out.storage_per_MPa[e] = float(a[5] / c);
      }
    }
  }
  if (bad_id >= 0)
    throw std::invalid_argument("block_average: material id " + std::to_string(bad_id) + " outside the table");
  return out;
}

std::vector<SiteMaterial> label_materials(const Materials& m) {
  std::vector<SiteMaterial> t(8);
  using core::Label;
  t[std::size_t(Label::kVoid)] = SiteMaterial{};
  t[std::size_t(Label::kPore)] = m.granulation;
  t[std::size_t(Label::kScaffold)] = m.titanium;
  t[std::size_t(Label::kCallus)] = m.granulation;
  t[std::size_t(Label::kCortical)] = m.cortical_bone;
  t[std::size_t(Label::kMarrow)] = m.marrow;
  t[std::size_t(Label::kPlate)] = m.steel;
  t[std::size_t(Label::kScrew)] = m.steel;
  return t;
}

std::vector<float> label_fraction(const core::Grid3& lattice, std::span<const std::uint8_t> labels,
                                  int factor, std::uint8_t label) {
  check_factor(lattice, labels.size(), factor, "label_fraction");
  const core::Grid3 eg = lattice.coarsened(factor);
  std::vector<std::uint32_t> count(eg.size(), 0);
  for_each_site(lattice, factor, [&](std::size_t e, std::size_t s) { count[e] += labels[s] == label; });
  std::vector<float> out(eg.size());
  const double sites = double(factor) * factor * factor;
  for (std::size_t e = 0; e < out.size(); ++e) out[e] = float(count[e] / sites);
  return out;
}

}  // namespace fgs::defect
