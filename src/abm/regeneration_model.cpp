#include "abm/regeneration_model.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace fgs::abm {

namespace {

using core::Label;

constexpr std::uint16_t kExitShift = 6;
constexpr std::uint16_t kSolidBit = 1u << 12;    // touches a fixed solid (bone, scaffold, plate, screw)
constexpr std::uint16_t kSurfaceBit = 1u << 13;  // touches a solid or a differentiated cell (refreshed)
constexpr std::uint16_t kExitMask = 0x3Fu << kExitShift;
constexpr std::uint8_t kActed = 255;             // mark_: acted today (divided, born, differentiated)
constexpr std::uint8_t kMigrated = 1;            // mark_: migrated today
constexpr std::uint8_t kNoStimulus = 255;        // phenotype_: no stimulus yet

// Phase ids for stream derivation.
constexpr int kPhaseDifferentiation = 0;
constexpr int kPhaseProliferation = 1;
constexpr int kPhaseMigration = 2;
constexpr int kPhaseColourOrder = 250;

bool cell_space(std::uint8_t label) {
  return label == std::uint8_t(Label::kPore) || label == std::uint8_t(Label::kCallus) ||
         label == std::uint8_t(Label::kMarrow);
}
bool fixed_solid(std::uint8_t label) {
  return label == std::uint8_t(Label::kCortical) || label == std::uint8_t(Label::kScaffold) ||
         label == std::uint8_t(Label::kPlate) || label == std::uint8_t(Label::kScrew);
}

// Moves the n randomly chosen entries of v to its front (partial Fisher-Yates).
void choose_front(std::vector<std::uint32_t>& v, std::size_t n, core::Rng& rng) {
  n = std::min(n, v.size());
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = i + rng.below(std::uint32_t(v.size() - i));
    std::swap(v[i], v[j]);
  }
}

}  // namespace

struct RegenerationModel::Scratch {
  std::array<std::vector<std::uint32_t>, kNumCellTypes> by_type;
  std::vector<std::uint32_t> list;
};

RegenerationModel::RegenerationModel(const core::Grid3& lattice, std::vector<std::uint8_t> labels,
                                     int fe_factor, const AbmOptions& options, const CellSources& sources)
    : lattice_(lattice), k_(fe_factor), options_(options), sources_(sources), labels_(std::move(labels)) {
  core::throw_if_broken(options_.validate().nested("abm"), "abm options");
  core::throw_if_broken(sources_.validate().nested("cells"), "cell sources");
  if (lattice_.nx <= 0 || lattice_.ny <= 0 || lattice_.nz <= 0 || !(lattice_.h > 0))
    throw std::invalid_argument("RegenerationModel: empty lattice or non-positive spacing");
  if (labels_.size() != lattice_.size())
    throw std::invalid_argument("RegenerationModel: labels size " + std::to_string(labels_.size()) +
                                " != lattice size " + std::to_string(lattice_.size()));
  if (k_ < 1 || lattice_.nx % k_ || lattice_.ny % k_ || lattice_.nz % k_)
    throw std::invalid_argument("RegenerationModel: lattice dims must be multiples of fe_factor " +
                                std::to_string(k_));
  if (lattice_.size() >= std::size_t(std::numeric_limits<std::uint32_t>::max()))
    throw std::invalid_argument("RegenerationModel: lattice over 2^32 sites");
  jumps_per_day_ = options_.jumps_per_day(lattice_.h);
  scaffold_sites_ = std::size_t(
      std::count(labels_.begin(), labels_.end(), std::uint8_t(Label::kScaffold)));
  if (jumps_per_day_ > 200) throw std::invalid_argument("RegenerationModel: over 200 jumps a day");
  elements_ = lattice_.coarsened(k_);

  const int nx = lattice_.nx, ny = lattice_.ny, nz = lattice_.nz;
  const std::int64_t sx = 1, sy = nx, sz = std::int64_t(nx) * ny;
  offset_ = {sx, -sx, sy, -sy, sz, -sz};
  const std::size_t n = lattice_.size();
  cell_.assign(n, 0);
  age_.assign(n, 0);
  mark_.assign(n, 0);
  tissue_.assign(n, std::uint8_t(Tissue::kGranulation));
  nbr_.assign(n, 0);

  // Marrow layers that are cell space.
  marrow_layer_ok_.assign(std::size_t(nz), options_.marrow_depth_mm > 0 ? 0 : 1);
  if (options_.marrow_depth_mm > 0) {
    const int depth = int(std::floor(options_.marrow_depth_mm / lattice_.h + 1e-9));
    for (const BoneEnd& end : find_bone_ends())
      for (int o = 0; o < depth; ++o) {
        const int k = end.layer + end.direction * o;
        if (k >= 0 && k < nz) marrow_layer_ok_[std::size_t(k)] = 1;
      }
  }

  // Static neighbour bits of every cell-space site.
#pragma omp parallel for schedule(static)
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        const std::size_t s = lattice_.index(i, j, k);
        if (!is_cell_space(s)) continue;
        const int c[3] = {i, j, k};
        const int dim[3] = {nx, ny, nz};
        std::uint16_t bits = 0;
        for (int d = 0; d < 6; ++d) {
          const int axis = d / 2, step = (d % 2 == 0) ? 1 : -1;
          const int q = c[axis] + step;
          if (q < 0 || q >= dim[axis]) {
            bits |= std::uint16_t(1u << (kExitShift + d));
            continue;
          }
          const auto t = std::size_t(std::int64_t(s) + offset_[d]);
          if (is_cell_space(t)) bits |= std::uint16_t(1u << d);
          else if (fixed_solid(labels_[t])) bits |= kSolidBit;
          else bits |= std::uint16_t(1u << (kExitShift + d));  // void or excluded marrow
        }
        if (bits & kSolidBit) bits |= kSurfaceBit;
        nbr_[s] = bits;
      }
    }
  }

  // Cell-space sites grouped by element, elements in index order and sites x fastest inside each:
  // counted, offset and filled in parallel (the order does not depend on the threads).
  const std::size_t ne = elements_.size();
  element_sites_.resize(ne);
  std::vector<std::uint32_t> per_element(ne, 0);
  auto for_sites_of = [&](std::size_t e, auto&& f) {
    const int ei = int(e % std::size_t(elements_.nx));
    const int ej = int((e / std::size_t(elements_.nx)) % std::size_t(elements_.ny));
    const int ek = int(e / (std::size_t(elements_.nx) * std::size_t(elements_.ny)));
    for (int k = ek * k_; k < (ek + 1) * k_; ++k)
      for (int j = ej * k_; j < (ej + 1) * k_; ++j)
        for (int i = ei * k_; i < (ei + 1) * k_; ++i) {
          const std::size_t s = lattice_.index(i, j, k);
          if (is_cell_space(s)) f(s);
        }
  };
#pragma omp parallel for schedule(static)
  for (std::int64_t e = 0; e < std::int64_t(ne); ++e)
    for_sites_of(std::size_t(e), [&](std::size_t) { ++per_element[std::size_t(e)]; });
  std::uint32_t total = 0;
  for (std::size_t e = 0; e < ne; ++e) {
    element_sites_[e].begin = total;
    total += per_element[e];
    element_sites_[e].end = total;
  }
  sites_.resize(total);
#pragma omp parallel for schedule(static)
  for (std::int64_t e = 0; e < std::int64_t(ne); ++e) {
    std::uint32_t at = element_sites_[std::size_t(e)].begin;
    for_sites_of(std::size_t(e), [&](std::size_t s) { sites_[at++] = std::uint32_t(s); });
  }
  sites_.shrink_to_fit();
  phenotype_.assign(ne, kNoStimulus);
  elem_cells_.assign(ne, 0);
  elem_cells_start_.assign(ne, 0);
  elem_type_cells_.assign(ne * kNumCellTypes, 0);
  for (const std::uint32_t s : sites_) pore_sites_ += labels_[s] == std::uint8_t(Label::kPore);
  elem_pore_tissue_.assign(ne * kNumTissueTypes, 0);
  for (std::size_t e = 0; e < ne; ++e) recount_pore_tissue(e);

  // Blocks of block_elements_^3 elements, 8 colours by block parity. A block's work reaches at most
  // J = max(2, jumps a day) sites beyond it (a migrating MSC: J; a daughter: 1, whose neighbours'
  // surface bits are updated: 2), so with a block edge B >= 2J sites two blocks of one colour (a
  // whole block apart) never touch the same site.
  const int reach = std::max(2, options_.enable_migration ? jumps_per_day_ : 2);
  block_elements_ = (2 * reach + k_ - 1) / k_;
  const int b = block_elements_;
  blocks_ = core::Grid3{(elements_.nx + b - 1) / b, (elements_.ny + b - 1) / b,
                        (elements_.nz + b - 1) / b, elements_.h * b, elements_.origin};
  block_elems_.resize(blocks_.size());
  for (int bk = 0; bk < blocks_.nz; ++bk)
    for (int bj = 0; bj < blocks_.ny; ++bj)
      for (int bi = 0; bi < blocks_.nx; ++bi) {
        const std::size_t bid = blocks_.index(bi, bj, bk);
        block_elems_[bid].begin = std::uint32_t(block_elem_list_.size());
        for (int ek = bk * b; ek < std::min((bk + 1) * b, elements_.nz); ++ek)
          for (int ej = bj * b; ej < std::min((bj + 1) * b, elements_.ny); ++ej)
            for (int ei = bi * b; ei < std::min((bi + 1) * b, elements_.nx); ++ei) {
              const std::size_t e = elements_.index(ei, ej, ek);
              if (element_sites_[e].end > element_sites_[e].begin)
                block_elem_list_.push_back(std::uint32_t(e));
            }
        block_elems_[bid].end = std::uint32_t(block_elem_list_.size());
        if (block_elems_[bid].end > block_elems_[bid].begin)
          colour_blocks_[(bi & 1) | ((bj & 1) << 1) | ((bk & 1) << 2)].push_back(std::uint32_t(bid));
      }
}

bool RegenerationModel::is_cell_space(std::size_t s) const {
  const std::uint8_t l = labels_[s];
  if (l == std::uint8_t(Label::kMarrow))
    return marrow_layer_ok_[s / (std::size_t(lattice_.nx) * std::size_t(lattice_.ny))] != 0;
  return cell_space(l);
}

std::uint32_t RegenerationModel::element_of(std::size_t s) const {
  const std::size_t i = s % std::size_t(lattice_.nx), t = s / std::size_t(lattice_.nx);
  const std::size_t j = t % std::size_t(lattice_.ny), k = t / std::size_t(lattice_.ny);
  return std::uint32_t(elements_.index(int(i) / k_, int(j) / k_, int(k) / k_));
}

namespace {
void add_relaxed(std::uint32_t& counter, int delta) {
  std::atomic_ref<std::uint32_t> c(counter);
  if (delta > 0) c.fetch_add(std::uint32_t(delta), std::memory_order_relaxed);
  else c.fetch_sub(std::uint32_t(-delta), std::memory_order_relaxed);
}
std::uint32_t load_relaxed(const std::uint32_t& counter) {
  return std::atomic_ref<std::uint32_t>(const_cast<std::uint32_t&>(counter)).load(std::memory_order_relaxed);
}
}  // namespace

void RegenerationModel::count_cell(std::uint32_t e, Cell type, int delta) {
  // Blocks of one colour may add cells to the same neighbouring element: relaxed atomic updates
  // commute, so the counts stay deterministic.
  add_relaxed(elem_cells_[e], delta);
  add_relaxed(elem_type_cells_[std::size_t(e) * kNumCellTypes + std::uint8_t(type)], delta);
}

void RegenerationModel::count_retyped(std::uint32_t e, Cell from, Cell to, std::uint32_t n) {
  add_relaxed(elem_type_cells_[std::size_t(e) * kNumCellTypes + std::uint8_t(from)], -int(n));
  add_relaxed(elem_type_cells_[std::size_t(e) * kNumCellTypes + std::uint8_t(to)], int(n));
}

std::uint32_t RegenerationModel::cells_of(std::uint32_t e, Cell type) const {
  return load_relaxed(elem_type_cells_[std::size_t(e) * kNumCellTypes + std::uint8_t(type)]);
}

// Every cell-space site of element e and of its face neighbours holds a cell, so no cell of e has a
// free face neighbour to divide into. Read during proliferation, where counts only grow (a count is
// raised after its cell is placed), so a true answer stays true for the rest of the phase whatever
// the other blocks do.
bool RegenerationModel::neighbourhood_full(std::uint32_t e) const {
  auto full = [&](std::size_t x) { return load_relaxed(elem_cells_[x]) >= element_sites_[x].end - element_sites_[x].begin; };
  if (!full(e)) return false;
  const int n[3] = {elements_.nx, elements_.ny, elements_.nz};
  int c[3] = {int(e % std::uint32_t(n[0])), int((e / std::uint32_t(n[0])) % std::uint32_t(n[1])),
              int(e / (std::uint32_t(n[0]) * std::uint32_t(n[1])))};
  for (int d = 0; d < 3; ++d)
    for (const int step : {-1, 1}) {
      int q[3] = {c[0], c[1], c[2]};
      q[d] += step;
      if (q[d] < 0 || q[d] >= n[d]) continue;
      if (!full(elements_.index(q[0], q[1], q[2]))) return false;
    }
  return true;
}

// Whether cells of this type (not MSCs) die under phenotype p (MSCs always do).
bool RegenerationModel::dies(Cell c, Phenotype p) const {
  if (c == Cell::kMsc) return true;
  if (p == Phenotype::kResorption) return true;
  if (favoured_cell(p) == c) return false;
  return !is_osteoblast(c) || options_.osteoblast_apoptosis_outside_bone_stimulus;
}

void RegenerationModel::recount_pore_tissue(std::size_t e) {
  std::uint32_t* n = &elem_pore_tissue_[e * kNumTissueTypes];
  std::fill(n, n + kNumTissueTypes, 0u);
  for (std::uint32_t i = element_sites_[e].begin; i < element_sites_[e].end; ++i) {
    const std::uint32_t s = sites_[i];
    if (labels_[s] == std::uint8_t(Label::kPore)) ++n[tissue_[s]];
  }
}

void RegenerationModel::recount_elements() {
  const std::int64_t ne = std::int64_t(element_sites_.size());
  elem_type_cells_.assign(std::size_t(ne) * kNumCellTypes, 0);
#pragma omp parallel for schedule(dynamic, 64)
  for (std::int64_t e = 0; e < ne; ++e) {
    std::uint32_t n = 0;
    std::uint32_t* by_type = &elem_type_cells_[std::size_t(e) * kNumCellTypes];
    for (std::uint32_t i = element_sites_[std::size_t(e)].begin; i < element_sites_[std::size_t(e)].end; ++i) {
      const std::uint8_t c = cell_[sites_[i]];
      n += c != 0;
      ++by_type[c];
    }
    by_type[0] = 0;
    elem_cells_[std::size_t(e)] = n;
  }
}

std::uint64_t RegenerationModel::stream_id(int day, int phase, std::uint64_t index) const {
  return (std::uint64_t(std::uint32_t(day)) << 40) ^ (std::uint64_t(phase) << 32) ^ index;
}

double RegenerationModel::activity(int day) const {
  return (options_.reduced_activity_after_days > 0 && day > options_.reduced_activity_after_days)
             ? options_.reduced_activity_factor
             : 1.0;
}

std::size_t RegenerationModel::events(double rate, std::size_t count, core::Rng& rng) const {
  const double x = rate * double(count);
  if (options_.rounding == EventRounding::kFloor) return std::size_t(std::floor(x + 1e-9));
  const double f = std::floor(x);
  return std::size_t(f) + ((rng.uniform() < x - f) ? 1 : 0);
}

bool RegenerationModel::touches_surface_now(std::size_t s) const {
  const std::uint16_t bits = nbr_[s];
  if (bits & kSolidBit) return true;
  for (int d = 0; d < 6; ++d)
    if ((bits & (1u << d)) && is_differentiated(Cell(cell_[std::size_t(std::int64_t(s) + offset_[d])])))
      return true;
  return false;
}

void RegenerationModel::update_surface_around(std::size_t s) {
  const std::uint16_t bits = nbr_[s];
  for (int d = 0; d < 6; ++d) {
    if (!(bits & (1u << d))) continue;
    const auto q = std::size_t(std::int64_t(s) + offset_[d]);
    nbr_[q] = std::uint16_t((nbr_[q] & ~kSurfaceBit) | (touches_surface_now(q) ? kSurfaceBit : 0));
  }
}

void RegenerationModel::place_cell(std::size_t site, Cell cell, int age_days) {
  if (site >= cell_.size() || !is_cell_space(site))
    throw std::invalid_argument("place_cell: site " + std::to_string(site) + " is not cell space");
  const Cell before = Cell(cell_[site]);
  if (before != Cell::kNone) count_cell(element_of(site), before, -1);
  if (cell != Cell::kNone) count_cell(element_of(site), cell, 1);
  cell_[site] = std::uint8_t(cell);
  age_[site] = cell != Cell::kNone ? std::uint8_t(std::clamp(age_days, 0, 255)) : 0;
  mark_[site] = 0;
  const auto tissue = std::uint8_t(matrix_of(cell));
  if (labels_[site] == std::uint8_t(Label::kPore) && tissue_[site] != tissue) {
    std::uint32_t* n = &elem_pore_tissue_[std::size_t(element_of(site)) * kNumTissueTypes];
    --n[tissue_[site]];
    ++n[tissue];
  }
  tissue_[site] = tissue;
  update_surface_around(site);
}

// Compact state: a tag, the number of cell-space sites (u64, little end first), one occupancy bit per
// cell-space site in sites_ order (the element grouping fixed by the labels), then the cell types and
// the ages of the occupied sites in that order. Other sites never hold a cell.
constexpr std::uint8_t kStateTag[4] = {'C', 'S', 'T', '1'};

std::vector<std::uint8_t> RegenerationModel::save_state() const {
  const std::size_t n = sites_.size(), nbits = (n + 7) / 8;
  std::size_t occupied = 0;
  for (std::uint32_t s : sites_) occupied += cell_[s] != 0;
  std::vector<std::uint8_t> state(sizeof kStateTag + 8 + nbits + 2 * occupied, 0);
  std::copy(std::begin(kStateTag), std::end(kStateTag), state.begin());
  for (int b = 0; b < 8; ++b) state[sizeof kStateTag + std::size_t(b)] = std::uint8_t(std::uint64_t(n) >> (8 * b));
  std::uint8_t* bits = state.data() + sizeof kStateTag + 8;
  std::uint8_t* cells = bits + nbits;
  std::uint8_t* ages = cells + occupied;
  std::size_t q = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t s = sites_[i];
    if (cell_[s] == 0) continue;
    bits[i / 8] |= std::uint8_t(1u << (i % 8));
    cells[q] = cell_[s];
    ages[q] = age_[s];
    ++q;
  }
  return state;
}

void RegenerationModel::restore_state(std::span<const std::uint8_t> state) {
  const std::size_t n = sites_.size(), nbits = (n + 7) / 8, head = sizeof kStateTag + 8;
  auto bad = [](const std::string& why) { throw std::invalid_argument("restore_state: " + why); };
  if (state.size() < head + nbits || !std::equal(std::begin(kStateTag), std::end(kStateTag), state.begin()))
    bad("not a state of this model (" + std::to_string(state.size()) + " bytes)");
  std::uint64_t count = 0;
  for (int b = 0; b < 8; ++b) count |= std::uint64_t(state[sizeof kStateTag + std::size_t(b)]) << (8 * b);
  if (count != n) bad(std::to_string(count) + " cell-space sites, expected " + std::to_string(n));
  const std::uint8_t* bits = state.data() + head;
  std::size_t occupied = 0;
  for (std::size_t i = 0; i < n; ++i) occupied += (bits[i / 8] >> (i % 8)) & 1u;
  if (state.size() != head + nbits + 2 * occupied)
    bad(std::to_string(state.size()) + " bytes, expected " + std::to_string(head + nbits + 2 * occupied));
  const std::uint8_t* cells = bits + nbits;
  const std::uint8_t* ages = cells + occupied;
  for (std::size_t q = 0; q < occupied; ++q)
    if (cells[q] == 0 || cells[q] >= kNumCellTypes) bad("invalid cell type " + std::to_string(cells[q]));
  std::fill(cell_.begin(), cell_.end(), 0);
  std::fill(age_.begin(), age_.end(), 0);
  std::fill(mark_.begin(), mark_.end(), 0);
  std::size_t q = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t s = sites_[i];
    if ((bits[i / 8] >> (i % 8)) & 1u) {
      cell_[s] = cells[q];
      age_[s] = ages[q];
      ++q;
    }
    tissue_[s] = std::uint8_t(matrix_of(Cell(cell_[s])));
  }
  rebuild_surface_bits();
  recount_elements();
  for (std::size_t e = 0; e < element_sites_.size(); ++e) recount_pore_tissue(e);
}

void RegenerationModel::rebuild_surface_bits() {
  const std::int64_t n = std::int64_t(sites_.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    const std::uint32_t s = sites_[std::size_t(i)];
    nbr_[s] = std::uint16_t((nbr_[s] & ~kSurfaceBit) | (touches_surface_now(s) ? kSurfaceBit : 0));
  }
}

std::vector<BoneEnd> RegenerationModel::find_bone_ends() const {
  const int nz = lattice_.nz;
  const std::size_t layer = std::size_t(lattice_.nx) * lattice_.ny;
  std::vector<std::uint8_t> has(nz, 0);
#pragma omp parallel for schedule(static)
  for (int k = 0; k < nz; ++k) {
    const auto* l = labels_.data() + std::size_t(k) * layer;
    has[k] = std::any_of(l, l + layer, [](std::uint8_t v) { return v == std::uint8_t(Label::kCortical); });
  }
  // A gap is a run of z-layers without cortical bone with bone on both sides; runs that reach the
  // lattice edge (padding beyond a cut bone end) are not gaps.
  std::vector<BoneEnd> ends;
  int k = 0;
  while (k < nz) {
    if (has[k]) {
      ++k;
      continue;
    }
    const int a = k;
    while (k < nz && !has[k]) ++k;
    if (a > 0 && k < nz) {
      ends.push_back({a - 1, -1});
      ends.push_back({k, +1});
    }
  }
  return ends;
}

SeedSummary RegenerationModel::seed_initial_cells() {
  SeedSummary summary;
  summary.ends = find_bone_ends();
  const int nx = lattice_.nx, ny = lattice_.ny, nz = lattice_.nz;
  auto layer_has_bone = [&](int k) {
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        if (labels_[lattice_.index(i, j, k)] == std::uint8_t(Label::kCortical)) return true;
    return false;
  };
  const int spacing = sources_.seed_layer_spacing;
  const int marrow_layers = int(std::floor(sources_.marrow_seed_depth_mm / lattice_.h + 1e-9));
  const int perio_layers = sources_.periosteum_seed_length_mm > 0
                               ? int(std::floor(sources_.periosteum_seed_length_mm / lattice_.h + 1e-9))
                               : nz;
  const auto age = std::uint8_t(options_.initial_msc_age_days);
  auto seed = [&](std::size_t s) {
    if (cell_[s] != 0) return false;
    cell_[s] = std::uint8_t(Cell::kMsc);
    age_[s] = age;
    mark_[s] = 0;
    return true;
  };
  for (const BoneEnd& end : summary.ends) {
    for (int o = 0; o < std::max(marrow_layers, perio_layers); o += spacing) {
      const int k = end.layer + end.direction * o;
      if (k < 0 || k >= nz || !layer_has_bone(k)) break;
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const std::size_t s = lattice_.index(i, j, k);
          const std::uint8_t l = labels_[s];
          if (l == std::uint8_t(Label::kMarrow) && sources_.seed_marrow && o < marrow_layers &&
              is_cell_space(s)) {
            summary.marrow_cells += seed(s);
          } else if (l == std::uint8_t(Label::kCallus) && sources_.seed_periosteum && o < perio_layers) {
            const int c[3] = {i, j, k};
            const int dim[3] = {nx, ny, nz};
            bool on_bone = false;
            for (int d = 0; d < 6 && !on_bone; ++d) {
              const int axis = d / 2, q = c[axis] + ((d % 2 == 0) ? 1 : -1);
              if (q >= 0 && q < dim[axis])
                on_bone = labels_[std::size_t(std::int64_t(s) + offset_[d])] ==
                          std::uint8_t(Label::kCortical);
            }
            if (on_bone) summary.periosteal_cells += seed(s);
          }
        }
    }
  }
  if (sources_.seed_cortical_end_faces)
    for (const BoneEnd& end : summary.ends) {
      // The gap-side layer in front of the cut cortex: its cell-space sites that face-touch bone.
      const int kg = end.layer - end.direction;
      if (kg < 0 || kg >= nz) continue;
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const std::size_t s = lattice_.index(i, j, kg);
          if (is_cell_space(s) && labels_[lattice_.index(i, j, end.layer)] == std::uint8_t(Label::kCortical))
            summary.end_face_cells += seed(s);
        }
    }
  for (std::size_t s : sites_) tissue_[s] = std::uint8_t(matrix_of(Cell(cell_[s])));
  recount_elements();
  return summary;
}

template <class PerBlock>
void RegenerationModel::for_each_block_coloured(int day, int phase, PerBlock&& per_block) {
  // The colour order is drawn per day and phase, so no direction is favoured across block borders.
  std::array<int, 8> order{0, 1, 2, 3, 4, 5, 6, 7};
  core::Rng rng(options_.seed, stream_id(day, kPhaseColourOrder, std::uint64_t(phase)));
  for (int i = 7; i > 0; --i) std::swap(order[i], order[rng.below(std::uint32_t(i + 1))]);
#pragma omp parallel
  {
    Scratch scratch;
    for (int c : order) {
      const auto& list = colour_blocks_[c];
      const std::int64_t n = std::int64_t(list.size());
#pragma omp for schedule(dynamic, 2)
      for (std::int64_t i = 0; i < n; ++i) per_block(list[std::size_t(i)], scratch);
    }
  }
}

void RegenerationModel::differentiate_and_die(std::uint32_t e, int day, Scratch& sc) {
  const std::uint8_t ph = phenotype_[e];
  if (ph == kNoStimulus || elem_cells_[e] == 0) return;
  const auto p = Phenotype(ph);
  // The types drawn from here: MSCs (to differentiate) and the types that die. An element with no
  // cell of them is skipped: its draws would change nothing. Only they are listed.
  std::uint32_t dying = 0;
  if (options_.enable_apoptosis)
    for (int t = 1; t < kNumCellTypes; ++t)
      if (dies(Cell(t), p)) dying |= 1u << t;
  const std::uint32_t wanted = dying | (1u << std::uint8_t(Cell::kMsc));
  bool acts = false;
  for (int t = 1; t < kNumCellTypes && !acts; ++t) acts = ((wanted >> t) & 1u) && cells_of(e, Cell(t)) > 0;
  if (!acts) return;
  core::Rng rng(options_.seed, stream_id(day, kPhaseDifferentiation, e));
  for (auto& v : sc.by_type) v.clear();
  for (std::uint32_t i = element_sites_[e].begin; i < element_sites_[e].end; ++i) {
    const std::uint32_t s = sites_[i];
    if ((wanted >> cell_[s]) & 1u) sc.by_type[cell_[s]].push_back(s);
  }
  auto& msc = sc.by_type[std::size_t(Cell::kMsc)];
  if (options_.enable_differentiation && p != Phenotype::kResorption && !msc.empty()) {
    auto& eligible = sc.list;
    eligible.clear();
    const auto min_age = std::uint8_t(options_.msc_min_age_days);
    for (const std::uint32_t s : msc)
      if (age_[s] >= min_age && (!options_.differentiation_on_surfaces_only || (nbr_[s] & kSurfaceBit)) &&
          !(sources_.marrow_cells_migrate_only && labels_[s] == std::uint8_t(Label::kMarrow)))
        eligible.push_back(s);
    const std::size_t n =
        std::min(events(options_.msc_differentiation * activity(day), eligible.size(), rng), eligible.size());
    choose_front(eligible, n, rng);
    const auto target = std::uint8_t(favoured_cell(p));
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t s = eligible[i];
      cell_[s] = target;
      age_[s] = 0;
      mark_[s] = kActed;
      update_surface_around(s);
    }
    if (n > 0) count_retyped(e, Cell::kMsc, Cell(target), std::uint32_t(n));
    if (n > 0)  // the MSCs left to die
      msc.erase(std::remove_if(msc.begin(), msc.end(), [&](std::uint32_t s) { return mark_[s] == kActed; }),
                msc.end());
  }
  if (!options_.enable_apoptosis) return;
  for (int t = 1; t < kNumCellTypes; ++t) {
    const Cell c = Cell(t);
    double rate = 0;
    switch (c) {
      case Cell::kMsc: rate = options_.msc_apoptosis; break;
      case Cell::kFibroblast: rate = options_.fibroblast_apoptosis; break;
      case Cell::kChondrocyte: rate = options_.chondrocyte_apoptosis; break;
      default: rate = options_.osteoblast_apoptosis; break;
    }
    auto& v = sc.by_type[std::size_t(t)];
    if (!((dying >> t) & 1u) || v.empty()) continue;
    const std::size_t n = std::min(events(rate, v.size(), rng), v.size());
    choose_front(v, n, rng);
    for (std::size_t i = 0; i < n; ++i) {
      cell_[v[i]] = 0;
      age_[v[i]] = 0;
      mark_[v[i]] = 0;
      if (c != Cell::kMsc) update_surface_around(v[i]);
    }
    if (n > 0) count_cell(e, c, -int(n));
  }
}

void RegenerationModel::proliferate(std::uint32_t e, int day, Scratch& sc) {
  const std::uint8_t ph = phenotype_[e];
  if (elem_cells_[e] == 0) return;
  // Skipped where no type here divides today or no cell has room to: the draws would change nothing.
  const Cell favoured = ph == kNoStimulus ? Cell::kNone : favoured_cell(Phenotype(ph));
  if (cells_of(e, Cell::kMsc) == 0 && (favoured == Cell::kNone || favoured == Cell::kMsc || cells_of(e, favoured) == 0))
    return;
  if (neighbourhood_full(e)) return;
  core::Rng rng(options_.seed, stream_id(day, kPhaseProliferation, e));
  // Only the types that divide here are listed: MSCs and the favoured type.
  const std::uint32_t wanted = (1u << std::uint8_t(Cell::kMsc)) | (favoured == Cell::kNone ? 0u : 1u << std::uint8_t(favoured));
  for (auto& v : sc.by_type) v.clear();
  for (std::uint32_t i = element_sites_[e].begin; i < element_sites_[e].end; ++i) {
    const std::uint32_t s = sites_[i];
    if (((wanted >> cell_[s]) & 1u) && mark_[s] == 0 &&
        !(sources_.marrow_cells_migrate_only && labels_[s] == std::uint8_t(Label::kMarrow)))
      sc.by_type[cell_[s]].push_back(s);
  }
  const double act = activity(day);
  for (int t = 1; t < kNumCellTypes; ++t) {
    const Cell c = Cell(t);
    double rate = 0;
    switch (c) {
      case Cell::kMsc: rate = options_.msc_proliferation; break;
      case Cell::kFibroblast: rate = options_.fibroblast_proliferation; break;
      case Cell::kChondrocyte: rate = options_.chondrocyte_proliferation; break;
      default: rate = options_.osteoblast_proliferation; break;
    }
    // MSCs always proliferate; the others only where the stimulus favours their type.
    if (c != Cell::kMsc && (ph == kNoStimulus || favoured_cell(Phenotype(ph)) != c)) continue;
    auto& v = sc.by_type[std::size_t(t)];
    const std::size_t n = std::min(events(rate * act, v.size(), rng), v.size());
    choose_front(v, n, rng);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t s = v[i];
      std::uint32_t free[6];
      int nfree = 0;
      const std::uint16_t bits = nbr_[s];
      for (int d = 0; d < 6; ++d) {
        if (!(bits & (1u << d))) continue;
        const auto q = std::uint32_t(std::int64_t(s) + offset_[d]);
        if (cell_[q] == 0) free[nfree++] = q;
      }
      if (nfree == 0) continue;  // no free neighbour, no division
      const std::uint32_t q = free[nfree == 1 ? 0 : rng.below(std::uint32_t(nfree))];
      cell_[q] = std::uint8_t(c);
      age_[q] = 0;
      mark_[q] = kActed;
      mark_[s] = kActed;
      if (c != Cell::kMsc) update_surface_around(q);
      count_cell(element_of(q), c, 1);
    }
  }
}

void RegenerationModel::migrate_block(std::uint32_t b, int day, Scratch& sc) {
  auto& list = sc.list;
  list.clear();
  for (std::uint32_t x = block_elems_[b].begin; x < block_elems_[b].end; ++x) {
    const std::uint32_t e = block_elem_list_[x];
    if (cells_of(e, Cell::kMsc) == 0) continue;
    for (std::uint32_t i = element_sites_[e].begin; i < element_sites_[e].end; ++i) {
      const std::uint32_t s = sites_[i];
      if (cell_[s] == std::uint8_t(Cell::kMsc) && mark_[s] == 0) list.push_back(s);
    }
  }
  if (list.empty()) return;
  core::Rng rng(options_.seed, stream_id(day, kPhaseMigration, b));
  // Random sequential update: the block's MSCs in random order, each making all its jumps.
  for (std::size_t i = list.size(); i > 1; --i) std::swap(list[i - 1], list[rng.below(std::uint32_t(i))]);
  const bool guided = options_.surface_guided_migration;
  const bool exits = options_.remove_cells_leaving_tissue;
  constexpr std::uint32_t kOut = std::numeric_limits<std::uint32_t>::max();
  for (std::uint32_t s : list) {
    const std::uint32_t from = s;
    bool removed = false;
    for (int jump = 0; jump < jumps_per_day_; ++jump) {
      std::uint32_t target[12];
      int n = 0;
      const std::uint16_t bits = nbr_[s];
      for (int d = 0; d < 6; ++d) {
        if (bits & (1u << d)) {
          const auto q = std::uint32_t(std::int64_t(s) + offset_[d]);
          if (cell_[q] == 0 && (!guided || (nbr_[q] & kSurfaceBit))) target[n++] = q;
        } else if (exits && (bits & (1u << (kExitShift + d)))) {
          target[n++] = kOut;  // leaves the tissue region
        }
      }
      // Nothing around this cell changes while it walks, so a blocked cell stays blocked today.
      if (n == 0) break;
      const std::uint32_t q = target[n == 1 ? 0 : rng.below(std::uint32_t(n))];
      const std::uint8_t a = age_[s];
      cell_[s] = 0;
      age_[s] = 0;
      if (q == kOut) {
        removed = true;
        break;
      }
      cell_[q] = std::uint8_t(Cell::kMsc);
      age_[q] = a;
      s = q;
    }
    if (removed) {
      count_cell(element_of(from), Cell::kMsc, -1);
      continue;
    }
    mark_[s] = kMigrated;
    if (s != from) {
      const std::uint32_t e0 = element_of(from), e1 = element_of(s);
      if (e0 != e1) {
        count_cell(e0, Cell::kMsc, -1);
        count_cell(e1, Cell::kMsc, 1);
      }
    }
  }
}

void RegenerationModel::end_of_day() {
  // Material update (matrix follows the cell) and ageing; marks cleared for the next day.
  const std::int64_t ne = std::int64_t(element_sites_.size());
  tissue_changed_.assign(std::size_t(ne), 0);
#pragma omp parallel for schedule(dynamic, 64)
  for (std::int64_t e = 0; e < ne; ++e) {
    // An element empty at the start and at the end of the day had no cell change its tissue.
    if (elem_cells_[std::size_t(e)] == 0 && elem_cells_start_[std::size_t(e)] == 0) continue;
    bool changed = false;
    std::uint32_t pore[kNumTissueTypes] = {};
    for (std::uint32_t i = element_sites_[std::size_t(e)].begin; i < element_sites_[std::size_t(e)].end;
         ++i) {
      const std::uint32_t s = sites_[i];
      const std::uint8_t c = cell_[s];
      const auto t = std::uint8_t(matrix_of(Cell(c)));
      if (tissue_[s] != t) tissue_[s] = t, changed = true;
      if (labels_[s] == std::uint8_t(Label::kPore)) ++pore[t];
      if (c == 0) continue;  // empty sites have age 0 and mark 0
      if (age_[s] < 255) ++age_[s];
      mark_[s] = 0;
    }
    tissue_changed_[std::size_t(e)] = changed;
    std::copy(pore, pore + kNumTissueTypes, &elem_pore_tissue_[std::size_t(e) * kNumTissueTypes]);
  }
}

void RegenerationModel::step(int day, std::span<const float> stimulus_per_element) {
  if (!stimulus_per_element.empty() && stimulus_per_element.size() != elements_.size())
    throw std::invalid_argument("RegenerationModel::step: stimulus has " +
                                std::to_string(stimulus_per_element.size()) + " values, expected " +
                                std::to_string(elements_.size()));
  if (day < 0) throw std::invalid_argument("RegenerationModel::step: negative day");
  const std::size_t ne = elements_.size();
  elem_cells_start_ = elem_cells_;
  if (stimulus_per_element.empty()) {
    std::fill(phenotype_.begin(), phenotype_.end(), kNoStimulus);
  } else {
    for (std::size_t e = 0; e < ne; ++e)
      phenotype_[e] = std::uint8_t(phenotype_for(double(stimulus_per_element[e])));
  }

  // 1. Differentiation and apoptosis, after the initial granulation days.
  if (day > options_.initial_granulation_days &&
      (options_.enable_differentiation || options_.enable_apoptosis) && !stimulus_per_element.empty()) {
    for_each_block_coloured(day, kPhaseDifferentiation, [&](std::uint32_t b, Scratch& sc) {
      for (std::uint32_t x = block_elems_[b].begin; x < block_elems_[b].end; ++x)
        differentiate_and_die(block_elem_list_[x], day, sc);
    });
  }
  // 2. Proliferation into free face neighbours.
  if (options_.enable_proliferation) {
    for_each_block_coloured(day, kPhaseProliferation, [&](std::uint32_t b, Scratch& sc) {
      for (std::uint32_t x = block_elems_[b].begin; x < block_elems_[b].end; ++x)
        proliferate(block_elem_list_[x], day, sc);
    });
  }
  // 3. MSC migration: each MSC that has not acted makes up to jumps_per_day jumps.
  if (options_.enable_migration && jumps_per_day_ > 0) {
    for_each_block_coloured(day, kPhaseMigration, [&](std::uint32_t b, Scratch& sc) {
      migrate_block(b, day, sc);
    });
  }
  // 4.-5. Material update and ageing.
  end_of_day();
}

void RegenerationModel::element_tissue_fractions(std::vector<float>& fractions,
                                                 std::vector<float>* cell_space_fraction) const {
  const std::size_t ne = elements_.size();
  fractions.assign(ne * kNumTissueTypes, 0.0f);
  if (cell_space_fraction) cell_space_fraction->assign(ne, 0.0f);
  const float per_site = 1.0f / float(k_ * k_ * k_);
#pragma omp parallel for schedule(dynamic, 64)
  for (std::int64_t e = 0; e < std::int64_t(ne); ++e) {
    const Span sp = element_sites_[std::size_t(e)];
    const std::uint32_t n = sp.end - sp.begin;
    if (n == 0) continue;
    std::array<std::uint32_t, kNumTissueTypes> c{};
    for (std::uint32_t i = sp.begin; i < sp.end; ++i) ++c[tissue_[sites_[i]]];
    for (int t = 0; t < kNumTissueTypes; ++t)
      fractions[std::size_t(e) * kNumTissueTypes + t] = float(c[t]) / float(n);
    if (cell_space_fraction) (*cell_space_fraction)[std::size_t(e)] = float(n) * per_site;
  }
}

std::array<std::size_t, kNumCellTypes> RegenerationModel::cell_counts() const {
  return metrics().cell_counts;
}

Metrics RegenerationModel::metrics() const {
  // From the per-element counts (cells of each type, kPore sites of each tissue), kept up to date by
  // every change, so no site is read.
  Metrics m;
  std::array<std::size_t, kNumTissueTypes> pore_tissue{};
  const std::size_t ne = element_sites_.size();
  for (std::size_t e = 0; e < ne; ++e) {
    for (int t = 1; t < kNumCellTypes; ++t) m.cell_counts[std::size_t(t)] += elem_type_cells_[e * kNumCellTypes + std::size_t(t)];
    for (int t = 0; t < kNumTissueTypes; ++t) pore_tissue[std::size_t(t)] += elem_pore_tissue_[e * kNumTissueTypes + std::size_t(t)];
  }
  m.cell_counts[0] = 0;  // empty sites are not cells
  m.pore_sites = pore_sites_;
  m.scaffold_sites = scaffold_sites_;
  std::size_t other = 0;
  for (int t = 1; t < kNumTissueTypes; ++t) other += pore_tissue[t];
  pore_tissue[std::size_t(Tissue::kGranulation)] = pore_sites_ - other;
  if (m.pore_sites > 0) {
    const double inv = 1.0 / double(m.pore_sites);
    m.ingrowth = double(pore_tissue[std::size_t(Tissue::kMatureBone)]) * inv;
    m.immature_fraction = double(pore_tissue[std::size_t(Tissue::kImmatureBone)]) * inv;
    for (int t = 0; t < kNumTissueTypes; ++t) m.scaffold_tissue_fractions[t] = double(pore_tissue[t]) * inv;
  }
  return m;
}

}  // namespace fgs::abm
