#pragma once
/// The lattice agent-based bone-regeneration model (mechanobiology.md section 2): one cell per
/// lattice site, daily rules driven by a per-FE-element stimulus.
///
/// Grids: the lattice (spacing h, typically 0.1 mm) holds nx*ny*nz sites, x fastest. The FE element
/// grid is lattice.coarsened(k): element (I,J,K) holds sites (kI..kI+k-1, ...), k^3 of them. The bone
/// axis is z.
///
/// Sites: labels kPore, kCallus and kMarrow are cell space (cells live, move and divide there; marrow
/// only within marrow_depth_mm of a bone end when that option is set); kCortical, kScaffold, kPlate
/// and kScrew are fixed solids (surfaces for guided migration); kVoid, excluded marrow and the lattice
/// edge are outside the tissue region.
///
/// Determinism: every random decision comes from a core::Rng stream whose id is derived from
/// (day, phase, element or block). Blocks of whole elements, at least 2 x jumps_per_day sites on an
/// edge, are processed in eight colours (block parity) so that two blocks processed at once never
/// touch the same site; inside a block the order is fixed or drawn from the block's stream. Results
/// depend on the seed only, never on the thread count.
///
/// Update order: a cell acts at most once a day (differentiates, dies, divides, is born or migrates).
/// Migration is a random sequential update: per block, the MSCs in random order, each making its
/// jumps_per_day jumps to random free face neighbours before the next one moves.
///
/// The rules, per FE element e with stimulus phenotype P (R = floor, or stochastic rounding):
///  - differentiation (day > initial_granulation_days): R(0.3 x eligible) MSCs chosen at random
///    become favoured_cell(P) (none under resorption); eligible = age >= msc_min_age_days and, by
///    default, touching a surface. An MSC seeded at day 0 is 5 days old on day 6, so with the
///    defaults the first differentiation happens on day 7.
///  - apoptosis (same days): R(rate x count) random cells of each type that P does not favour; MSCs
///    always die at 0.05; osteoblasts only under resorption unless
///    osteoblast_apoptosis_outside_bone_stimulus.
///  - proliferation: R(rate x count) random cells of each type that has not acted try to divide
///    (MSCs always, the others only when P favours them); the daughter (age 0) takes a random free
///    face neighbour; no free neighbour, no division.
///  - migration (MSCs that have not acted): each jump to a random free cell-space face neighbour
///    (touching a surface, when surface-guided) or out of the tissue region (then removed); a cell
///    with no such neighbour stops for the day.
///  - material update: each cell-space site's tissue = matrix_of(cell); ageing: +1 day.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "abm/options.hpp"
#include "abm/rules.hpp"
#include "core/grid.hpp"
#include "core/rng.hpp"

namespace fgs::abm {

/// One bone end found from the labels: the cortical z-layer facing the defect gap.
struct BoneEnd {
  int layer = 0;      ///< z index of the last cortical layer before the gap
  int direction = 0;  ///< +1: the bone segment continues towards larger z; -1: towards smaller z
};

/// Counts of the seeding.
struct SeedSummary {
  std::vector<BoneEnd> ends;         ///< bone ends found (usually 2)
  std::size_t marrow_cells = 0;      ///< MSCs placed in marrow
  std::size_t periosteal_cells = 0;  ///< MSCs placed in the periosteal ring
  std::size_t end_face_cells = 0;    ///< MSCs placed in front of the cortical end faces
};

/// Metrics of the current state (after the last material update).
struct Metrics {
  std::array<std::size_t, kNumCellTypes> cell_counts{};  ///< cells of each type, indexed by Cell
  std::size_t pore_sites = 0;      ///< scaffold region minus scaffold: kPore sites
  std::size_t scaffold_sites = 0;  ///< kScaffold sites
  double ingrowth = 0;             ///< mature-bone kPore sites / pore_sites, in [0, 1]
  double immature_fraction = 0;    ///< immature-bone kPore sites / pore_sites
  /// Tissue fractions over the kPore sites, indexed by Tissue (sum 1).
  std::array<double, kNumTissueTypes> scaffold_tissue_fractions{};
};

class RegenerationModel {
 public:
  /// lattice: the site grid [mm]; labels: lattice.size() core::Label values; fe_factor k >= 1 with
  /// nx, ny, nz multiples of k. Validates the options and the shapes (throws core::InputError for
  /// options, std::invalid_argument for shapes). No cells are placed.
  /// `sources` says where seed_initial_cells places MSCs and whether marrow MSCs only migrate.
  RegenerationModel(const core::Grid3& lattice, std::vector<std::uint8_t> labels, int fe_factor,
                    const AbmOptions& options = {}, const CellSources& sources = {});

  /// Places the initial MSCs (CellSources): in the marrow on every seed_layer_spacing-th layer within
  /// marrow_seed_depth_mm of each bone end, on the periosteal ring (kCallus sites face-touching
  /// kCortical, in z-layers that hold bone) on every seed_layer_spacing-th layer from each end, and,
  /// when asked, on the cell-space sites of the gap-side layer in front of each cortical end face.
  /// Bone ends are the cortical z-layers bounding a gap: a run of z-layers without cortical bone that
  /// has bone on both sides (runs reaching the lattice edge, e.g. void padding, are not gaps).
  SeedSummary seed_initial_cells();

  /// One day, in the published order: differentiation and apoptosis (only when day >
  /// initial_granulation_days), proliferation, migration, material update, ageing.
  /// stimulus_per_element: S for each FE element (element_grid().size() values, x fastest), or empty
  /// before the first FE solve (then only MSCs act: they proliferate and migrate).
  void step(int day, std::span<const float> stimulus_per_element);

  /// Places one cell (tests and restarts); the site must be cell space. Age in days.
  void place_cell(std::size_t site, Cell cell, int age_days = 0);

  /// The state between two days, for checkpoints: one occupancy bit per cell-space site and the type
  /// and age of each cell (about 1/8 + 2 x occupied fraction bytes per cell-space site; cells never
  /// sit elsewhere). Only meaningful to a model with the same lattice and labels.
  std::vector<std::uint8_t> save_state() const;
  /// Restores a save_state() of a model with the same lattice and labels; the tissue is rederived
  /// from the cells. Throws std::invalid_argument for a state of another size, format or model, or an
  /// invalid cell type.
  void restore_state(std::span<const std::uint8_t> state);

  const core::Grid3& lattice() const { return lattice_; }
  const core::Grid3& element_grid() const { return elements_; }
  int fe_factor() const { return k_; }
  const AbmOptions& options() const { return options_; }
  /// Random-walk jumps an MSC makes a day on this lattice.
  int jumps_per_day() const { return jumps_per_day_; }

  /// Per site (lattice.size()): the Cell values.
  const std::vector<std::uint8_t>& cells() const { return cell_; }
  /// Per site: cell ages [days], saturating at 255.
  const std::vector<std::uint8_t>& ages() const { return age_; }
  /// Per site: the Tissue values as of the last material update (granulation on sites that are not
  /// cell space; only cell-space sites are meaningful). For the evaluator's rule of mixtures.
  const std::vector<std::uint8_t>& tissue() const { return tissue_; }
  /// Per element (element_grid().size()): 1 where the last step() changed the tissue of a site (the
  /// elements whose rule-of-mixtures properties can have changed), else 0. Empty before the first step.
  const std::vector<std::uint8_t>& tissue_changed() const { return tissue_changed_; }
  /// Per site: the labels given at construction.
  const std::vector<std::uint8_t>& labels() const { return labels_; }

  /// Per element, the fraction of its cell-space sites holding each tissue: shape
  /// element_grid().size() x kNumTissueTypes (tissue fastest); all zero for elements without cell
  /// space. cell_space_fraction (optional, element_grid().size()): cell-space sites / k^3.
  void element_tissue_fractions(std::vector<float>& fractions,
                                std::vector<float>* cell_space_fraction = nullptr) const;

  /// Cells of each type over the whole lattice, indexed by Cell.
  std::array<std::size_t, kNumCellTypes> cell_counts() const;
  /// Ingrowth, immature fraction, tissue fractions in the scaffold region and cell counts.
  Metrics metrics() const;
  /// The bone ends found from the labels (see seed_initial_cells), in increasing z.
  std::vector<BoneEnd> find_bone_ends() const;

 private:
  struct Span {
    std::uint32_t begin, end;
  };
  struct Scratch;
  template <class PerBlock>
  void for_each_block_coloured(int day, int phase, PerBlock&& per_block);
  void differentiate_and_die(std::uint32_t element, int day, Scratch& scratch);
  void proliferate(std::uint32_t element, int day, Scratch& scratch);
  void migrate_block(std::uint32_t block, int day, Scratch& scratch);
  bool touches_surface_now(std::size_t site) const;
  void update_surface_around(std::size_t site);
  void rebuild_surface_bits();
  std::uint32_t element_of(std::size_t site) const;
  bool is_cell_space(std::size_t site) const;
  void count_cell(std::uint32_t element, Cell type, int delta);
  void count_retyped(std::uint32_t element, Cell from, Cell to, std::uint32_t n);
  std::uint32_t cells_of(std::uint32_t element, Cell type) const;
  bool neighbourhood_full(std::uint32_t element) const;
  bool dies(Cell type, Phenotype p) const;
  void recount_elements();
  void recount_pore_tissue(std::size_t element);
  void end_of_day();
  double activity(int day) const;
  std::size_t events(double rate, std::size_t count, core::Rng& rng) const;
  std::uint64_t stream_id(int day, int phase, std::uint64_t index) const;

  core::Grid3 lattice_;
  core::Grid3 elements_;
  int k_ = 1;
  AbmOptions options_;
  CellSources sources_;
  int jumps_per_day_ = 0;
  std::array<std::int64_t, 6> offset_{};

  std::vector<std::uint8_t> labels_;
  std::size_t scaffold_sites_ = 0;
  std::vector<std::uint8_t> marrow_layer_ok_;  ///< per z-layer: marrow there is cell space
  std::vector<std::uint8_t> cell_;
  std::vector<std::uint8_t> age_;
  std::vector<std::uint8_t> mark_;    ///< per site: 0 free to act, 1 migrated, 255 acted otherwise
  std::vector<std::uint8_t> tissue_;
  std::vector<std::uint8_t> tissue_changed_;  ///< per element: a tissue changed in the last step
  std::vector<std::uint16_t> nbr_;    ///< per site: bits 0-5 cell-space neighbour, 6-11 exit, 12 touches a solid, 13 touches a solid or a differentiated cell (kept current)

  std::vector<Span> element_sites_;       ///< per element: range in sites_
  std::vector<std::uint32_t> elem_cells_;        ///< per element: cells in it now (atomic updates)
  std::vector<std::uint32_t> elem_cells_start_;  ///< per element: cells at the start of the day
  /// Per element, kNumCellTypes counts (type fastest, index 0 unused): cells of each type now (atomic
  /// updates). They let the daily phases skip elements in which a rule has nothing to act on.
  std::vector<std::uint32_t> elem_type_cells_;
  /// Per element, kNumTissueTypes counts: its kPore sites holding each tissue as of the last material
  /// update (kept by end_of_day, place_cell and restore_state; metrics() sums them).
  std::vector<std::uint32_t> elem_pore_tissue_;
  std::size_t pore_sites_ = 0;
  std::vector<std::uint32_t> sites_;      ///< cell-space site indices grouped by element
  std::vector<std::uint8_t> phenotype_;   ///< per element, this day's Phenotype (255: no stimulus)
  int block_elements_ = 1;                ///< block edge in elements
  core::Grid3 blocks_;                    ///< block grid (element grid coarsened by block_elements_)
  std::array<std::vector<std::uint32_t>, 8> colour_blocks_;  ///< active blocks of each colour
  std::vector<Span> block_elems_;                             ///< per block: range in block_elem_list_
  std::vector<std::uint32_t> block_elem_list_;                ///< active elements grouped by block
};

}  // namespace fgs::abm
