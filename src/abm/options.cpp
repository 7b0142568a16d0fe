#include "abm/options.hpp"

#include <cmath>
#include <string>

#include "core/violation.hpp"

namespace fgs::abm {

namespace {
void rate(core::FirstViolation& check, double r, const char* key) {
  check.require(std::isfinite(r) && r >= 0.0 && r <= 1.0, key, r, "a daily rate in [0, 1]");
}
}  // namespace

core::Violation AbmOptions::validate() const {
  core::FirstViolation check;
  rate(check, msc_proliferation, "msc_proliferation");
  rate(check, msc_apoptosis, "msc_apoptosis");
  rate(check, msc_differentiation, "msc_differentiation");
  rate(check, fibroblast_proliferation, "fibroblast_proliferation");
  rate(check, fibroblast_apoptosis, "fibroblast_apoptosis");
  rate(check, chondrocyte_proliferation, "chondrocyte_proliferation");
  rate(check, chondrocyte_apoptosis, "chondrocyte_apoptosis");
  rate(check, osteoblast_proliferation, "osteoblast_proliferation");
  rate(check, osteoblast_apoptosis, "osteoblast_apoptosis");
  rate(check, reduced_activity_factor, "reduced_activity_factor");
  check.require(std::isfinite(migration_speed_um_per_h) && migration_speed_um_per_h >= 0.0 &&
              migration_speed_um_per_h <= 1.0e4,
          "migration_speed_um_per_h", migration_speed_um_per_h, "a speed in [0, 1e4] um/h");
  check.require(msc_min_age_days >= 0 && msc_min_age_days <= 250, "msc_min_age_days", msc_min_age_days,
          "an integer in [0, 250]");
  check.require(initial_msc_age_days >= 0 && initial_msc_age_days <= 250, "initial_msc_age_days",
          initial_msc_age_days, "an integer in [0, 250]");
  check.require(initial_granulation_days >= 0, "initial_granulation_days", initial_granulation_days,
          ">= 0");
  check.require(reduced_activity_after_days >= 0, "reduced_activity_after_days",
          reduced_activity_after_days, ">= 0 (0 = never)");
  check.require(std::isfinite(marrow_depth_mm), "marrow_depth_mm", marrow_depth_mm,
          "finite (<= 0: all marrow)");
  return check.result();
}

core::Violation CellSources::validate() const {
  core::FirstViolation check;
  check.require(std::isfinite(marrow_seed_depth_mm) && marrow_seed_depth_mm >= 0.0 && marrow_seed_depth_mm <= 1e4,
          "marrow_seed_depth_mm", marrow_seed_depth_mm, "in [0, 1e4] mm");
  check.require(std::isfinite(periosteum_seed_length_mm) && periosteum_seed_length_mm <= 1e4,
          "periosteum_seed_length_mm", periosteum_seed_length_mm, "finite, <= 1e4 mm (<= 0: whole bone segment)");
  check.require(seed_layer_spacing >= 1 && seed_layer_spacing <= 1000, "seed_layer_spacing", seed_layer_spacing,
          "an integer in [1, 1000]");
  return check.result();
}

int AbmOptions::jumps_per_day(double h_mm) const {
  // 1e-9 guards exact ratios against round-off (e.g. 25 um/h on 0.1 mm gives exactly 6).
  return int(std::floor(migration_speed_um_per_h * 24.0 / (1000.0 * h_mm) + 1e-9));
}

}  // namespace fgs::abm
