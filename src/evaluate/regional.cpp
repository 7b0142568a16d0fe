#include "evaluate/regional.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "abm/rules.hpp"
#include "core/error.hpp"
#include "core/format.hpp"

namespace fgs::evaluate {

namespace {
constexpr auto kPore = std::uint8_t(core::Label::kPore);
constexpr auto kMature = std::uint8_t(abm::Tissue::kMatureBone);
}  // namespace

core::Violation RegionalOptions::validate() const {
  if (!(end_bin_mm > 0)) return core::broken("end_bin_mm", end_bin_mm, "must be > 0");
  if (!(ring_mm > 0)) return core::broken("ring_mm", ring_mm, "must be > 0");
  if (!(front_threshold > 0 && front_threshold <= 1))
    return core::broken("front_threshold", front_threshold, "must be in (0, 1]");
  return {};
}

const char* to_string(RegionKind kind) {
  switch (kind) {
    case RegionKind::kEnd: return "end";
    case RegionKind::kDistal: return "end_distal";
    case RegionKind::kProximal: return "end_proximal";
    case RegionKind::kRow: return "row";
    case RegionKind::kRing: return "ring";
  }
  return "?";
}

double RegionalSeries::ingrowth_percent(std::size_t day, std::size_t bin) const {
  const std::uint64_t n = bins.at(bin).pore_sites;
  return n > 0 ? 100.0 * double(mature.at(day * bins.size() + bin)) / double(n) : 0.0;
}

double RegionalSeries::front_depth_mm(std::size_t day, RegionKind side) const {
  std::vector<RegionBin> b;
  std::vector<std::uint64_t> m;
  for (std::size_t i = 0; i < bins.size(); ++i)
    if (bins[i].kind == side) {
      b.push_back(bins[i]);
      m.push_back(mature.at(day * bins.size() + i));
    }
  return evaluate::front_depth_mm(b, m, front_threshold);
}

double front_depth_mm(std::span<const RegionBin> side_bins, std::span<const std::uint64_t> mature,
                      double threshold) {
  if (side_bins.size() != mature.size()) throw std::invalid_argument("front_depth_mm: sizes differ");
  double depth = 0;
  for (std::size_t b = 0; b < side_bins.size(); ++b) {
    const std::uint64_t n = side_bins[b].pore_sites;
    if (n > 0 && double(mature[b]) >= threshold * double(n)) depth = std::max(depth, side_bins[b].hi_mm);
  }
  return depth;
}

// Layout: the bins of each kind are found from the pore sites' positions; layers carry their end
// bins, (i, j) columns their ring, and each pore site (in box order: k, then j, then i) its row.
RegionalLayout::RegionalLayout(const defect::DefectModel& model, const AxialPhase& phase,
                               const RegionalOptions& options)
    : labels_(&model.labels), lattice_(model.lattice), box_(model.scaffold_box), options_(options) {
  core::throw_if_broken(options_.validate().nested("regional"), "evaluation options");
  const core::Grid3& g = lattice_;
  const double h = g.h;
  const int bx = box_.hi[0] - box_.lo[0], by = box_.hi[1] - box_.lo[1], bz = box_.hi[2] - box_.lo[2];
  if (bx < 0 || by < 0 || bz < 0 || box_.hi[0] > g.nx || box_.hi[1] > g.ny || box_.hi[2] > g.nz)
    throw std::invalid_argument("RegionalLayout: scaffold box outside the lattice");
  const auto& labels = model.labels;
  const double cx = model.scaffold_origin_mm[0], cy = model.scaffold_origin_mm[1];

  // Pass 1: pore sites per layer, per x-line and per column.
  std::vector<std::uint64_t> layer_pores(std::size_t(bz), 0), column_pores(std::size_t(bx) * by, 0);
  line_pore_begin_.assign(std::size_t(bz) * by + 1, 0);
  for (int k = 0; k < bz; ++k)
    for (int j = 0; j < by; ++j) {
      std::uint64_t n = 0;
      for (int i = 0; i < bx; ++i)
        if (labels[g.index(box_.lo[0] + i, box_.lo[1] + j, box_.lo[2] + k)] == kPore) {
          ++n;
          ++column_pores[std::size_t(j) * bx + i];
        }
      const std::size_t line = std::size_t(k) * by + j;
      line_pore_begin_[line + 1] = line_pore_begin_[line] + n;
      layer_pores[std::size_t(k)] += n;
    }
  layer_pore_begin_.assign(std::size_t(bz) + 1, 0);
  for (int k = 0; k < bz; ++k) layer_pore_begin_[k + 1] = layer_pore_begin_[k] + layer_pores[std::size_t(k)];
  pore_sites_ = layer_pore_begin_.back();

  // Distance of a layer's centre from the two bone end faces, in sites (half-integers inside the defect).
  auto layer_bin = [&](int k, bool& distal) {
    const int kk = box_.lo[2] + k;
    const double dd = std::max(0.0, (kk - model.defect_k0) + 0.5), dp = std::max(0.0, model.defect_k1 - kk - 0.5);
    distal = dd <= dp;
    return int(std::floor((distal ? dd : dp) * h / options_.end_bin_mm));
  };
  int n_distal = 0, n_proximal = 0;
  for (int k = 0; k < bz; ++k) {
    if (layer_pores[std::size_t(k)] == 0) continue;
    bool distal = false;
    const int b = layer_bin(k, distal);
    (distal ? n_distal : n_proximal) = std::max(distal ? n_distal : n_proximal, b + 1);
  }
  const int n_end = std::max(n_distal, n_proximal);

  auto ring_of = [&](int i, int j) {
    const double x = g.origin[0] + (box_.lo[0] + i + 0.5) * h - cx, y = g.origin[1] + (box_.lo[1] + j + 0.5) * h - cy;
    return int(std::floor(std::hypot(x, y) / options_.ring_mm));
  };
  int n_ring = 0;
  for (int j = 0; j < by; ++j)
    for (int i = 0; i < bx; ++i)
      if (column_pores[std::size_t(j) * bx + i] > 0) n_ring = std::max(n_ring, ring_of(i, j) + 1);

  // Pass 2 (rows): floor(u_z) per pore site, parallel over layers (each writes its own range).
  std::vector<std::int32_t> raw_row;
  int row_min = 0, n_row = 0;
  if (phase && pore_sites_ > 0) {
    raw_row.resize(pore_sites_);
    const double z_scaffold0 = model.scaffold_origin_mm[2];
#pragma omp parallel for schedule(dynamic, 4)
    for (int k = 0; k < bz; ++k) {
      std::uint64_t p = layer_pore_begin_[std::size_t(k)];
      const double z = g.origin[2] + (box_.lo[2] + k + 0.5) * h - z_scaffold0;
      for (int j = 0; j < by; ++j)
        for (int i = 0; i < bx; ++i)
          if (labels[g.index(box_.lo[0] + i, box_.lo[1] + j, box_.lo[2] + k)] == kPore) {
            const double x = g.origin[0] + (box_.lo[0] + i + 0.5) * h - cx,
                         y = g.origin[1] + (box_.lo[1] + j + 0.5) * h - cy;
            raw_row[p++] = std::int32_t(std::floor(phase(std::hypot(x, y), z)));
          }
    }
    const auto [lo, hi] = std::minmax_element(raw_row.begin(), raw_row.end());
    row_min = *lo;
    n_row = *hi - *lo + 1;
  }
  if (std::size_t(n_end) * 3 + n_row + n_ring >= std::numeric_limits<std::uint16_t>::max())
    throw std::invalid_argument("RegionalLayout: too many bins");

  // The bins, kinds in RegionKind order.
  const std::uint32_t end0 = 0, distal0 = end0 + n_end, proximal0 = distal0 + n_distal,
                      row0 = proximal0 + n_proximal, ring0 = row0 + n_row;
  auto add = [&](RegionKind kind, int n, double w) {
    for (int b = 0; b < n; ++b) bins_.push_back({kind, b, b * w, (b + 1) * w, 0});
  };
  add(RegionKind::kEnd, n_end, options_.end_bin_mm);
  add(RegionKind::kDistal, n_distal, options_.end_bin_mm);
  add(RegionKind::kProximal, n_proximal, options_.end_bin_mm);
  for (int b = 0; b < n_row; ++b)
    bins_.push_back({RegionKind::kRow, b, std::numeric_limits<double>::infinity(),
                     -std::numeric_limits<double>::infinity(), 0});
  add(RegionKind::kRing, n_ring, options_.ring_mm);

  layer_end_bin_.assign(std::size_t(bz), 0);
  layer_side_bin_.assign(std::size_t(bz), 0);
  for (int k = 0; k < bz; ++k) {
    if (layer_pores[std::size_t(k)] == 0) continue;
    bool distal = false;
    const int b = layer_bin(k, distal);
    layer_end_bin_[std::size_t(k)] = end0 + b;
    layer_side_bin_[std::size_t(k)] = (distal ? distal0 : proximal0) + b;
    bins_[end0 + b].pore_sites += layer_pores[std::size_t(k)];
    bins_[layer_side_bin_[std::size_t(k)]].pore_sites += layer_pores[std::size_t(k)];
  }
  column_ring_.assign(std::size_t(bx) * by, 0);
  for (int j = 0; j < by; ++j)
    for (int i = 0; i < bx; ++i) {
      const std::uint64_t n = column_pores[std::size_t(j) * bx + i];
      if (n == 0) continue;
      const auto q = std::uint16_t(ring0 + ring_of(i, j));
      column_ring_[std::size_t(j) * bx + i] = q;
      bins_[q].pore_sites += n;
    }
  if (n_row > 0) {
    pore_row_.resize(pore_sites_);
    for (int k = 0; k < bz; ++k) {
      // Row extents along z from the distal bone end face.
      const double z_lo = (box_.lo[2] + k - model.defect_k0) * h, z_hi = z_lo + h;
      for (std::uint64_t p = layer_pore_begin_[std::size_t(k)]; p < layer_pore_begin_[std::size_t(k) + 1]; ++p) {
        const auto q = std::uint16_t(row0 + (raw_row[p] - row_min));
        pore_row_[p] = q;
        RegionBin& bin = bins_[q];
        ++bin.pore_sites;
        bin.lo_mm = std::min(bin.lo_mm, z_lo);
        bin.hi_mm = std::max(bin.hi_mm, z_hi);
      }
    }
    for (int b = 0; b < n_row; ++b) {
      RegionBin& bin = bins_[row0 + b];
      if (bin.pore_sites == 0) bin.lo_mm = bin.hi_mm = 0;  // cannot happen between two rows that have
      // Whole sites: round off the last bits of (layers x h) (14 x 0.2 = 2.8000000000000003).
      bin.lo_mm = std::round(bin.lo_mm * 1e9) / 1e9;
      bin.hi_mm = std::round(bin.hi_mm * 1e9) / 1e9;
    }
  }
}

std::vector<std::uint64_t> RegionalLayout::mature_sites(std::span<const std::uint8_t> tissue) const {
  const core::Grid3& g = lattice_;
  if (tissue.size() != g.size()) throw std::invalid_argument("RegionalLayout: tissue of another lattice");
  const auto& labels = *labels_;
  const int bx = box_.hi[0] - box_.lo[0], by = box_.hi[1] - box_.lo[1], bz = box_.hi[2] - box_.lo[2];
  const bool rows = !pore_row_.empty();
  std::vector<std::uint64_t> layer(std::size_t(std::max(bz, 0)), 0), total(bins_.size(), 0);
#pragma omp parallel
  {
    std::vector<std::uint64_t> local(bins_.size(), 0);  // rows and rings
#pragma omp for schedule(dynamic, 4) nowait
    for (int k = 0; k < bz; ++k) {
      if (layer_pore_begin_[std::size_t(k) + 1] == layer_pore_begin_[std::size_t(k)]) continue;
      std::uint64_t n = 0;
      for (int j = 0; j < by; ++j) {
        const std::size_t line = std::size_t(k) * by + j;
        std::uint64_t p = line_pore_begin_[line];
        if (line_pore_begin_[line + 1] == p) continue;
        const std::size_t s0 = g.index(box_.lo[0], box_.lo[1] + j, box_.lo[2] + k);
        // Most x-lines hold no bone for most of a run: memchr finds that at memory speed.
        if (!std::memchr(tissue.data() + s0, kMature, std::size_t(bx))) continue;
        const std::uint16_t* ring = column_ring_.data() + std::size_t(j) * bx;
        for (int i = 0; i < bx; ++i) {
          if (labels[s0 + i] != kPore) continue;
          if (tissue[s0 + i] == kMature) {
            ++n;
            ++local[ring[i]];
            if (rows) ++local[pore_row_[p]];
          }
          ++p;
        }
      }
      layer[std::size_t(k)] = n;
    }
#pragma omp critical
    for (std::size_t b = 0; b < local.size(); ++b) total[b] += local[b];
  }
  for (int k = 0; k < bz; ++k) {
    total[layer_end_bin_[std::size_t(k)]] += layer[std::size_t(k)];
    total[layer_side_bin_[std::size_t(k)]] += layer[std::size_t(k)];
  }
  return total;
}

void RegionalLayout::record(std::span<const std::uint8_t> tissue, RegionalSeries& series) const {
  if (series.bins.size() != bins_.size()) throw std::invalid_argument("RegionalLayout::record: series of other bins");
  const auto m = mature_sites(tissue);
  series.mature.insert(series.mature.end(), m.begin(), m.end());
}

RegionalSeries RegionalLayout::series() const {
  RegionalSeries s;
  s.bins = bins_;
  s.front_threshold = options_.front_threshold;
  return s;
}

RegionalLayout::AxialPhase axial_phase_of(const geometry::SolvedDesign& solved) {
  return [&solved](double r_mm, double z_mm) { return geometry::axial_phase(solved, r_mm, z_mm); };
}

}  // namespace fgs::evaluate
