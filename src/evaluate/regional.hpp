#pragma once
/// Where bone grows: the ingrowth of the scaffold's pore sites region by region. The regions are
/// computed once from the defect model's geometry (RegionalLayout); each day one pass over the pore
/// sites counts the mature bone of every region (RegionalLayout::record).
///
/// Ingrowth of a region is the global definition (abm::Metrics::ingrowth) restricted to it:
/// kPore sites whose tissue is mature bone / kPore sites of the region. Four kinds of region:
///  - kEnd: distance from the NEAREST bone end face (the planes z = defect_k0 h and z = defect_k1 h
///    where the defect meets the bone segments), bins of end_bin_mm; a site's distance is its centre's.
///  - kDistal / kProximal: the same bins restricted to the sites nearer the distal / proximal face
///    (ties go distal), so kEnd bin b = kDistal bin b + kProximal bin b. The front depths use these.
///  - kRow: rows of unit cells along the axis, floor(u_z) of geometry::axial_phase (row 0 is the
///    distal one, partial rows at the ends included); none when no phase is given.
///  - kRing: rings of ring_mm around the scaffold axis, by the radius of the site centre.
/// Every kind partitions the pore sites, so its pore-weighted mean ingrowth is the global ingrowth.
#include <cstdint>
#include <functional>
#include <span>
#include <type_traits>
#include <vector>

#include "defect/defect_model.hpp"
#include "geometry/lattice.hpp"
#include "core/violation.hpp"

namespace fgs::evaluate {

struct RegionalOptions {
  double end_bin_mm = 1.0;  ///< width of the distance-from-bone-end bins [mm], > 0
  /// Width of the radial rings [mm], > 0. 0.75 mm puts ring edges on both radii of the default
  /// femur's cortex (inner 7.5 = 10 rings, outer 10.5 = 14 rings = the scaffold radius), so rings 0-9
  /// face the marrow canal and rings 10-13 the cortical wall, where the two MSC sources enter; it is
  /// also well below the paper's unit cells (~3.4 mm), so a gradient across the radius shows.
  double ring_mm = 0.75;
  /// The ingrowth front from a bone end: the far edge of the farthest bin on that side whose
  /// mature-bone fraction is >= this (bins without pore sites never count); 0 when there is none.
  /// A dip near the face (a strut layer, a slow first bin) does not hide bone behind it. In (0, 1].
  double front_threshold = 0.5;
  /// The first rule broken, if any (keys: the member names).
  core::Violation validate() const;
};

/// Kinds of region (int32 so that RegionBin has no padding: it is written to checkpoints as bytes).
enum class RegionKind : std::int32_t { kEnd = 0, kDistal = 1, kProximal = 2, kRow = 3, kRing = 4 };
inline constexpr int kNumRegionKinds = 5;
/// "end", "end_distal", "end_proximal", "row", "ring".
const char* to_string(RegionKind kind);

/// One region. lo_mm / hi_mm: kEnd, kDistal, kProximal: distance from the (nearest / that) bone end
/// face; kRow: extent of its sites along z from the distal bone end face; kRing: radius.
struct RegionBin {
  RegionKind kind = RegionKind::kEnd;
  std::int32_t index = 0;  ///< within its kind, from 0 (at the face / the distal row / the axis)
  double lo_mm = 0, hi_mm = 0;
  std::uint64_t pore_sites = 0;
};
static_assert(std::is_trivially_copyable_v<RegionBin> && sizeof(RegionBin) == 32, "RegionBin: bytes, no padding");

/// The regional records of a run: the bins and, per recorded day (day 0 first), the mature-bone pore
/// sites of every bin.
struct RegionalSeries {
  std::vector<RegionBin> bins;
  double front_threshold = 0.5;     ///< RegionalOptions::front_threshold of the run
  std::vector<std::uint64_t> mature;  ///< days() x bins.size(), day-major

  std::size_t days() const { return bins.empty() ? 0 : mature.size() / bins.size(); }
  /// Mature bone of `bin` on recorded day `day`, percent of the bin's pore sites (0 for an empty bin).
  double ingrowth_percent(std::size_t day, std::size_t bin) const;
  /// Front depth from the distal (kDistal) or proximal (kProximal) face on recorded day `day` [mm].
  double front_depth_mm(std::size_t day, RegionKind side) const;
};

/// The front depth (RegionalOptions::front_threshold) over the bins of one side, with their
/// mature-bone pore sites: the largest hi_mm of a bin at or above the threshold, 0 if none.
double front_depth_mm(std::span<const RegionBin> side_bins, std::span<const std::uint64_t> mature,
                      double threshold);

/// The regions of a defect model's pore sites. Keeps a reference to the model's labels.
class RegionalLayout {
 public:
  /// u_z [cells] at (radius, height) [mm, scaffold frame]; see geometry::axial_phase.
  using AxialPhase = std::function<double(double r_mm, double z_mm)>;
  /// phase: empty for no kRow bins. Throws core::InputError for bad options.
  RegionalLayout(const defect::DefectModel& model, const AxialPhase& phase, const RegionalOptions& options = {});

  /// All bins, kinds in RegionKind order, each kind's bins by index.
  const std::vector<RegionBin>& bins() const { return bins_; }
  std::uint64_t pore_sites() const { return pore_sites_; }
  /// Mature-bone kPore sites of every bin (bins() order). tissue: abm::Tissue per lattice site
  /// (abm::RegenerationModel::tissue()). One pass over the scaffold's sites, parallel over z-layers
  /// with integer counts: the result does not depend on the thread count.
  std::vector<std::uint64_t> mature_sites(std::span<const std::uint8_t> tissue) const;
  /// Appends today's mature_sites() to `series` (whose bins must be bins()).
  void record(std::span<const std::uint8_t> tissue, RegionalSeries& series) const;
  /// An empty series of these bins.
  RegionalSeries series() const;

 private:
  const std::vector<std::uint8_t>* labels_;
  core::Grid3 lattice_;
  defect::SiteBox box_;
  RegionalOptions options_;
  std::vector<RegionBin> bins_;
  std::uint64_t pore_sites_ = 0;
  std::vector<std::uint32_t> layer_end_bin_;   ///< per box layer: its kEnd bin (index in bins_)
  std::vector<std::uint32_t> layer_side_bin_;  ///< per box layer: its kDistal or kProximal bin
  std::vector<std::uint64_t> layer_pore_begin_;  ///< per box layer + 1: first pore site (box order)
  std::vector<std::uint64_t> line_pore_begin_;   ///< per box x-line (j fastest, then k) + 1: the same
  std::vector<std::uint16_t> column_ring_;     ///< per box (i, j): ring (index in bins_)
  std::vector<std::uint16_t> pore_row_;        ///< per pore site (box order): row (index in bins_)
};

/// The axial phase of a solved design (geometry::axial_phase), for RegionalLayout.
RegionalLayout::AxialPhase axial_phase_of(const geometry::SolvedDesign& solved);

}  // namespace fgs::evaluate
