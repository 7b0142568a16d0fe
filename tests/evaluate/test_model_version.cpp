// The model version guards every evaluation cache: a key carries evaluate::kModelVersion, so a value
// computed by an older model is never served for a newer one, but only if every commit that changes
// the numbers also changes the version. Two commits did not (their changes were within the solver
// tolerance). This test pins the numbers of a short production-path run of the tiny case to the
// version they were recorded under, so a change of the numbers without a new version fails here.
//
// After a deliberate change of the numbers: change kModelVersion (src/evaluate/model_version.hpp),
// then rewrite the record with
//   FGS_RECORD_MODEL_NUMBERS=1 build/tests/evaluate/test_evaluate --gtest_filter='ModelVersion.*'
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "evaluate/model_version.hpp"
#include "evaluate/regeneration.hpp"
#include "fem/poroelastic.hpp"
#include "io/run_folder.hpp"
#include "tiny_case.hpp"

namespace {

using namespace fgs;

const char* const kRecord = FGS_SOURCE_DIR "/tests/evaluate/model_numbers.json";

// What a default evaluation computes, on the tiny case: the closure, the day-0 stress, and the 9-day
// poroelastic day loop of the evaluate tests (MINRES at the production tolerance, as in full-size
// runs). FE elements of 0.5 mm give the displacement block more than the 10 000 dofs below which its
// multigrid has no coarse level, so the coarse levels' arithmetic is in the numbers too.
nlohmann::ordered_json tiny_run_numbers() {
  evaluate::RegenerationOptions o = test::tiny_options(1);
  o.fidelity.fe_element_mm = 0.5;
  std::size_t displacement_dofs = 0;
  o.on_poroelastic_problem = [&](int, const fem::PoroelasticProblem& p) { displacement_dofs = p.solid.force_N.size(); };
  const auto run = evaluate::run_regeneration(test::tiny_case(), o);
  EXPECT_GT(displacement_dofs, 2u * std::size_t(fem::PoroelasticOptions{}.multigrid.coarse_max_dofs))
      << "the case no longer has a coarse multigrid level";
  const auto& ev = run.evaluation;
  nlohmann::ordered_json v;
  v["porosity_model"] = ev.porosity_model;
  v["porosity_voxel"] = ev.porosity_voxel;
  v["day0_peak_von_mises_MPa"] = ev.peak_von_mises_MPa;
  v["day0_p99_von_mises_MPa"] = ev.p99_von_mises_MPa;
  v["day0_p999_von_mises_MPa"] = ev.p999_von_mises_MPa;
  v["displacement_dofs"] = double(displacement_dofs);
  for (const auto& d : run.days) {
    const std::string day = "day" + std::to_string(d.day) + "_";
    if (d.fe_update) {
      v[day + "mean_stimulus_pores"] = d.mean_stimulus_pores;
      v[day + "p99_von_mises_MPa"] = d.p99_von_mises_MPa;
      for (std::size_t b = 0; b < d.pore_band_fractions.size(); ++b)
        v[day + "pore_band_" + std::to_string(b)] = d.pore_band_fractions[b];
    }
    if (d.day == ev.horizon_days) {
      v[day + "ingrowth_percent"] = d.ingrowth_percent;
      v[day + "immature_percent"] = d.immature_percent;
      for (std::size_t k = 0; k < d.cells.size(); ++k) v[day + "cells_" + std::to_string(k)] = double(d.cells[k]);
    }
  }
  return v;
}

bool same_number(double a, double b) {
  // Last-bit differences (another BLAS kernel on another CPU) stay far inside 1e-9 relative; a change
  // of the iterate within the MINRES tolerance moves these values by 1e-6 or more.
  return a == b || std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b));
}

}  // namespace

TEST(ModelVersion, TheNumbersOfATinyRunArePinnedToTheModelVersion) {
  const auto numbers = tiny_run_numbers();
  ASSERT_FALSE(numbers.empty());

  if (std::getenv("FGS_RECORD_MODEL_NUMBERS") != nullptr) {
    const nlohmann::ordered_json j = {{"model_version", evaluate::kModelVersion}, {"numbers", numbers}};
    io::write_file_atomic(kRecord, j.dump(2) + "\n");
    GTEST_SKIP() << "recorded " << numbers.size() << " numbers for model version " << evaluate::kModelVersion
                 << " in " << kRecord;
  }

  std::ifstream in(kRecord);
  ASSERT_TRUE(in) << kRecord << " is missing";
  const auto record = nlohmann::json::parse(in);
  const std::string recorded_version = record.at("model_version");
  const auto& recorded = record.at("numbers");

  std::ostringstream diff;
  int differing = 0;
  const auto differ = [&](const std::string& name, const std::string& was, const std::string& now) {
    if (++differing <= 8) diff << "\n  " << name << ": recorded " << was << ", now " << now;
  };
  for (const auto& [name, value] : numbers.items()) {
    if (!recorded.contains(name)) differ(name, "(none)", value.dump());
    else if (!same_number(recorded.at(name).get<double>(), value.get<double>())) differ(name, recorded.at(name).dump(), value.dump());
  }
  for (const auto& [name, value] : recorded.items())
    if (!numbers.contains(name)) differ(name, value.dump(), "(none)");

  if (recorded_version == evaluate::kModelVersion) {
    EXPECT_EQ(differing, 0) << differing << " numbers of the tiny run differ from those recorded for model version "
                            << recorded_version << ":" << diff.str()
                            << "\nA commit that changes an evaluation's numbers must change kModelVersion "
                               "(src/evaluate/model_version.hpp), or caches from older builds serve stale "
                               "values; then record the new numbers (see this test's header).";
  } else {
    ADD_FAILURE() << kRecord << " holds the numbers of model version " << recorded_version << ", this build is "
                  << evaluate::kModelVersion << " (" << differing
                  << " numbers differ): record them for the new version (see this test's header).";
  }
}
