#pragma once
/// Options of the lattice regeneration model: the paper's Table 2 rates, the published model's
/// ambiguities as documented switches, and the initial-seeding geometry.
#include <cstdint>

#include "core/violation.hpp"

namespace fgs::abm {

/// How a per-element expected number of events (rate x count) becomes an integer.
enum class EventRounding : std::uint8_t {
  kFloor,       ///< floor(rate x count): the published rule (an element needs count >= 1/rate to act)
  kStochastic,  ///< floor(x) plus one more with probability frac(x): same mean, acts on small counts
};

/// Where the initial MSCs are placed (RegenerationModel::seed_initial_cells) and what the marrow's
/// MSCs may do. The source paper names no cell source; the defaults are those of the group's public
/// lattice-model code (shared/reference/mechanobiology.md §2b, 2020 version). A defect file's
/// [cells] table sets them (defect::DefectSpec::cells).
struct CellSources {
  bool seed_marrow = true;            ///< MSCs in the marrow next to each bone end
  double marrow_seed_depth_mm = 2.0;  ///< ... within this distance of each bone end [mm]
  bool seed_periosteum = true;        ///< MSCs on the callus sites face-touching cortical bone
  /// ... over this length from each bone end [mm]; <= 0: the whole bone segment (in practice the
  /// callus sleeve over the bone end, the only callus that touches the cortex's outer surface).
  double periosteum_seed_length_mm = 0.0;
  int seed_layer_spacing = 3;         ///< marrow and periosteum seeded on every n-th z-layer from the bone end
  /// MSCs on every cell-space site in front of each cut cortex (the gap-side layer face-touching
  /// the cortical end face: the scaffold's outer pores and any callus there). Not in the public
  /// code; an option for the paper's "MSCs concentrated along the cortical interface" (Fig. 5).
  bool seed_cortical_end_faces = false;
  /// MSCs on marrow sites migrate but neither proliferate nor differentiate (the public code, whose
  /// marrow lies outside the FE domain). Off: the marrow is cell space like the callus.
  bool marrow_cells_migrate_only = false;
  /// The first rule broken, if any (keys: the member names).
  core::Violation validate() const;
};

/// Every rate is per day; lengths in mm; times in days.
struct AbmOptions {
  // --- Table 2 (per day) ---
  double msc_proliferation = 0.6;
  double msc_apoptosis = 0.05;
  double msc_differentiation = 0.3;
  double fibroblast_proliferation = 0.55;
  double fibroblast_apoptosis = 0.05;
  double chondrocyte_proliferation = 0.2;
  double chondrocyte_apoptosis = 0.1;
  double osteoblast_proliferation = 0.3;  ///< immature and mature osteoblasts alike
  double osteoblast_apoptosis = 0.16;     ///< immature and mature osteoblasts alike
  /// MSC migration speed [um/h]. On the lattice it becomes floor(speed x 24 h / h) random-walk jumps
  /// a day: 30 um/h at h = 0.1 mm is 7.2, rounded down to 7 (an effective 29.2 um/h); see
  /// jumps_per_day().
  double migration_speed_um_per_h = 30.0;

  // --- timing ---
  int msc_min_age_days = 6;          ///< an MSC differentiates only when at least this old [days]
  int initial_granulation_days = 5;  ///< no differentiation or apoptosis on days 1..this
  int initial_msc_age_days = 0;      ///< age of the seeded MSCs at day 0 [days]

  // --- ambiguities of the published model (defaults: the later, scaffold-guided version) ---
  /// MSC jumps accepted only onto sites that touch a surface (scaffold, bone, plate, screw or a
  /// differentiated cell). Default on (later version); off = free random walk (earlier version).
  bool surface_guided_migration = true;
  /// MSCs differentiate only on a surface (as above). Default on (later version).
  bool differentiation_on_surfaces_only = true;
  /// Osteoblasts die at their rate whenever the stimulus does not favour their own type (earlier
  /// version). Default off (later version): osteoblasts die only under resorption (S <= 0.01).
  bool osteoblast_apoptosis_outside_bone_stimulus = false;
  /// After this day proliferation and differentiation rates are multiplied by
  /// reduced_activity_factor (later version: activity reduced after ~15 days). 0 = never (default:
  /// the source paper states no reduction and its ingrowth keeps rising to day 150).
  int reduced_activity_after_days = 0;
  double reduced_activity_factor = 0.5;  ///< in [0, 1]
  /// An MSC may jump out of the tissue region (onto a void site or off the lattice) and is then
  /// removed, as published. Off: the tissue region's boundary reflects.
  bool remove_cells_leaving_tissue = true;
  EventRounding rounding = EventRounding::kFloor;

  // --- rule switches (for studies and tests; all on in the model) ---
  bool enable_migration = true;
  bool enable_proliferation = true;
  bool enable_differentiation = true;
  bool enable_apoptosis = true;

  /// Marrow sites within this distance of a bone end [mm] are cell space; deeper marrow counts as
  /// outside the tissue region (an MSC stepping there is removed, as in the public code, which keeps
  /// marrow MSCs only near the bone ends). <= 0 (default): all marrow is cell space.
  double marrow_depth_mm = 0.0;

  std::uint64_t seed = 1;  ///< random seed

  /// The first rule broken, if any (keys: the member names).
  core::Violation validate() const;
  /// Random-walk jumps a day on a lattice of spacing h_mm: floor(speed x 24 / (1000 h_mm)).
  int jumps_per_day(double h_mm) const;
};

}  // namespace fgs::abm
