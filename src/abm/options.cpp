#include "abm/options.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"

namespace fgs::abm {

namespace {
void require(bool ok, const char* key, double value, const char* rule) {
  if (!ok) throw core::InputError("abm options", std::string("abm.") + key, std::to_string(value), rule);
}
void rate(double r, const char* key) {
  require(std::isfinite(r) && r >= 0.0 && r <= 1.0, key, r, "a daily rate in [0, 1]");
}
}  // namespace

void AbmOptions::validate() const {
  rate(msc_proliferation, "msc_proliferation");
  rate(msc_apoptosis, "msc_apoptosis");
  rate(msc_differentiation, "msc_differentiation");
  rate(fibroblast_proliferation, "fibroblast_proliferation");
  rate(fibroblast_apoptosis, "fibroblast_apoptosis");
  rate(chondrocyte_proliferation, "chondrocyte_proliferation");
  rate(chondrocyte_apoptosis, "chondrocyte_apoptosis");
  rate(osteoblast_proliferation, "osteoblast_proliferation");
  rate(osteoblast_apoptosis, "osteoblast_apoptosis");
  rate(reduced_activity_factor, "reduced_activity_factor");
  require(std::isfinite(migration_speed_um_per_h) && migration_speed_um_per_h >= 0.0 &&
              migration_speed_um_per_h <= 1.0e4,
          "migration_speed_um_per_h", migration_speed_um_per_h, "a speed in [0, 1e4] um/h");
  require(msc_min_age_days >= 0 && msc_min_age_days <= 250, "msc_min_age_days", msc_min_age_days,
          "an integer in [0, 250]");
  require(initial_msc_age_days >= 0 && initial_msc_age_days <= 250, "initial_msc_age_days",
          initial_msc_age_days, "an integer in [0, 250]");
  require(initial_granulation_days >= 0, "initial_granulation_days", initial_granulation_days,
          ">= 0");
  require(reduced_activity_after_days >= 0, "reduced_activity_after_days",
          reduced_activity_after_days, ">= 0 (0 = never)");
  require(std::isfinite(marrow_seed_depth_mm) && marrow_seed_depth_mm >= 0.0,
          "marrow_seed_depth_mm", marrow_seed_depth_mm, ">= 0 mm");
  require(std::isfinite(periosteum_seed_length_mm), "periosteum_seed_length_mm",
          periosteum_seed_length_mm, "finite (<= 0: whole bone segment)");
  require(std::isfinite(marrow_depth_mm), "marrow_depth_mm", marrow_depth_mm,
          "finite (<= 0: all marrow)");
  require(seed_layer_spacing >= 1, "seed_layer_spacing", seed_layer_spacing, ">= 1");
}

int AbmOptions::jumps_per_day(double h_mm) const {
  // 1e-9 guards exact ratios against round-off (e.g. 25 um/h on 0.1 mm gives exactly 6).
  return int(std::floor(migration_speed_um_per_h * 24.0 / (1000.0 * h_mm) + 1e-9));
}

}  // namespace fgs::abm
